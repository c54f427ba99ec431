//! An RGB picture and its PNG encoding.

/// Why a picture could not be encoded as PNG.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    /// The picture has a zero side, or its pixel buffer does not match its size.
    #[error("a {width}×{height} picture needs {expected} bytes of RGB, it has {actual}")]
    BadSize {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
        /// Bytes its size needs.
        expected: usize,
        /// Bytes it has.
        actual: usize,
    },
    /// The encoder failed.
    #[error("PNG encoding failed: {0}")]
    Encoding(#[from] png::EncodingError),
}

/// An 8-bit RGB picture, row-major, top row first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Picture {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `width × height × 3` bytes: red, green, blue of each pixel.
    pub rgb: Vec<u8>,
}

impl Picture {
    /// A picture of one colour.
    pub fn filled(width: u32, height: u32, color: [u8; 3]) -> Picture {
        let pixels = width as usize * height as usize;
        Picture {
            width,
            height,
            rgb: color.repeat(pixels),
        }
    }

    /// The colour of pixel `(x, y)` (`y = 0` is the top row); none outside the picture.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let at = (y as usize * self.width as usize + x as usize) * 3;
        let px = self.rgb.get(at..at + 3)?;
        Some([px[0], px[1], px[2]])
    }

    /// The picture as PNG bytes (8-bit RGB). Fails only for a zero side or a pixel buffer that
    /// does not match the size.
    pub fn to_png(&self) -> Result<Vec<u8>, PngError> {
        let expected = self.width as usize * self.height as usize * 3;
        if self.width == 0 || self.height == 0 || self.rgb.len() != expected {
            return Err(PngError::BadSize {
                width: self.width,
                height: self.height,
                expected,
                actual: self.rgb.len(),
            });
        }
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&self.rgb)?;
        writer.finish()?;
        Ok(bytes)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Decodes PNG bytes into a picture (RGB only).
    pub(crate) fn decode(bytes: &[u8]) -> Picture {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().expect("valid PNG header");
        let mut rgb = vec![0; reader.output_buffer_size().expect("sane size")];
        let info = reader.next_frame(&mut rgb).expect("valid PNG data");
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        rgb.truncate(info.buffer_size());
        Picture {
            width: info.width,
            height: info.height,
            rgb,
        }
    }

    #[test]
    fn png_round_trips_size_and_pixels() {
        let mut picture = Picture::filled(7, 5, [10, 20, 30]);
        let at = (3 * 7 + 4) * 3;
        picture.rgb[at..at + 3].copy_from_slice(&[200, 100, 50]);
        let decoded = decode(&picture.to_png().expect("valid picture"));
        assert_eq!((decoded.width, decoded.height), (7, 5));
        assert_eq!(decoded.pixel(4, 3), Some([200, 100, 50]));
        assert_eq!(decoded.pixel(0, 0), Some([10, 20, 30]));
        assert_eq!(decoded, picture);
    }

    #[test]
    fn bad_sizes_are_errors() {
        assert!(Picture::filled(0, 4, [0; 3]).to_png().is_err());
        let mut short = Picture::filled(3, 3, [0; 3]);
        short.rgb.pop();
        assert!(matches!(short.to_png(), Err(PngError::BadSize { .. })));
        assert_eq!(short.pixel(3, 0), None);
    }
}
