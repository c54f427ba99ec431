//! The report's charts, drawn by `plotters` into inline SVG: success rates as horizontal bars
//! with their 95 % intervals, and histograms of per-trial counts. No font is loaded: plotters
//! estimates text widths and writes the labels as SVG text, which the browser sets.

use homie_metrics::Estimate;
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;

/// The width of every chart, px.
const WIDTH: u32 = 520;
/// The titles' font (plotters sets SVG text at 1/1.24 of the size given).
const TITLE: (&str, u32) = ("sans-serif", 18);
/// The axis labels' font.
const LABELS: (&str, u32) = ("sans-serif", 15);
/// The bars' colour.
const BAR: RGBColor = RGBColor(76, 120, 168);
/// The interval marks' colour.
const INTERVAL: RGBColor = RGBColor(30, 30, 30);

/// Why a chart could not be drawn (plotters' drawing error, as text).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot draw the chart `{title}`: {message}")]
pub struct ChartError {
    title: String,
    message: String,
}

/// A chart error for `title` from a plotters error.
fn chart_error(title: &str) -> impl Fn(&dyn std::fmt::Display) -> ChartError + '_ {
    move |e| ChartError {
        title: title.to_string(),
        message: e.to_string(),
    }
}

/// One bar: its label and the rate (0..=1) with its interval; `None` draws no bar (undefined).
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    /// The label on the axis.
    pub label: String,
    /// The rate and its interval.
    pub value: Option<Estimate>,
}

/// Horizontal bars in percent, one per row, each with its interval drawn as an error bar.
pub fn interval_bars(title: &str, bars: &[Bar]) -> Result<String, ChartError> {
    let error = chart_error(title);
    // Two rows at least: plotters cannot map a one-value axis (a lone bar gets an empty row).
    let rows = bars.len().max(2);
    let height = 90 + 26 * u32::try_from(rows).unwrap_or(u32::MAX / 64).min(400);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| error(&e))?;
        let label_width = bars
            .iter()
            .map(|b| b.label.chars().count())
            .max()
            .unwrap_or(4);
        let label_area = u32::try_from(label_width.min(28) * 7 + 12).unwrap_or(200);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, TITLE)
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(label_area)
            .build_cartesian_2d(0f64..100f64, (0..rows - 1).into_segmented())
            .map_err(|e| error(&e))?;
        let labels: Vec<&str> = bars.iter().map(|b| b.label.as_str()).collect();
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_labels(11)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .max_light_lines(1)
            .label_style(LABELS)
            .axis_desc_style(LABELS)
            .y_labels(rows)
            .y_label_formatter(&|v| match v {
                // The first bar at the top: rows are drawn bottom-up.
                SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => rows
                    .checked_sub(i + 1)
                    .and_then(|row| labels.get(row))
                    .copied()
                    .unwrap_or("")
                    .to_string(),
                SegmentValue::Last => String::new(),
            })
            .x_desc("%")
            .draw()
            .map_err(|e| error(&e))?;
        let defined = bars
            .iter()
            .enumerate()
            .filter_map(|(i, b)| b.value.map(|v| (rows - 1 - i, v)));
        let shown: Vec<(usize, Estimate)> = defined.collect();
        chart
            .draw_series(shown.iter().map(|(i, v)| {
                let (top, bottom) = (SegmentValue::Exact(*i), SegmentValue::Exact(*i + 1));
                let mut bar = Rectangle::new([(0.0, top), (v.value * 100.0, bottom)], BAR.filled());
                bar.set_margin(4, 4, 0, 0);
                bar
            }))
            .map_err(|e| error(&e))?;
        chart
            .draw_series(shown.iter().map(|(i, v)| {
                ErrorBar::new_horizontal(
                    SegmentValue::CenterOf(*i),
                    v.low * 100.0,
                    v.value * 100.0,
                    v.high * 100.0,
                    INTERVAL.stroke_width(2),
                    10,
                )
            }))
            .map_err(|e| error(&e))?;
        root.present().map_err(|e| error(&e))?;
    }
    Ok(svg)
}

/// A histogram of `values` over the bins `0..=max_bin` (values above `max_bin` go to the last
/// bin), with the bins labelled by `label`.
pub fn histogram(
    title: &str,
    axis: &str,
    values: &[usize],
    max_bin: usize,
    label: &dyn Fn(usize) -> String,
) -> Result<String, ChartError> {
    let error = chart_error(title);
    let mut counts = vec![0usize; max_bin + 1];
    for &value in values {
        counts[value.min(max_bin)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0).max(1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, 240)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| error(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, TITLE)
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(44)
            .build_cartesian_2d((0..max_bin).into_segmented(), 0..top + top / 10 + 1)
            .map_err(|e| error(&e))?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .max_light_lines(1)
            .label_style(LABELS)
            .axis_desc_style(LABELS)
            .x_labels((max_bin + 1).min(21))
            .x_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => label(*i),
                SegmentValue::Last => String::new(),
            })
            .x_desc(axis)
            .y_desc("trials")
            .draw()
            .map_err(|e| error(&e))?;
        // Drawn bin by bin, in order (plotters' Histogram series sums in a hash map, whose
        // order, and so the SVG's, would change from run to run).
        chart
            .draw_series(
                counts
                    .iter()
                    .enumerate()
                    .filter(|(_, n)| **n > 0)
                    .map(|(bin, &n)| {
                        let corners = [
                            (SegmentValue::Exact(bin), n),
                            (SegmentValue::Exact(bin + 1), 0),
                        ];
                        let mut bar = Rectangle::new(corners, BAR.filled());
                        bar.set_margin(0, 0, 2, 2);
                        bar
                    }),
            )
            .map_err(|e| error(&e))?;
        root.present().map_err(|e| error(&e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_metrics::IntervalMethod;

    fn estimate(value: f64) -> Option<Estimate> {
        Some(Estimate {
            value,
            low: value - 0.1,
            high: value + 0.05,
            method: IntervalMethod::Wilson,
        })
    }

    #[test]
    fn bars_draw_a_rectangle_per_defined_rate_and_name_every_label() {
        let bars = [
            Bar {
                label: "long-horizon".into(),
                value: estimate(0.5),
            },
            Bar {
                label: "logical".into(),
                value: None,
            },
        ];
        let svg = interval_bars("SR by attribute", &bars).expect("chart");
        assert!(svg.starts_with("<svg"), "{svg}");
        assert!(svg.contains("long-horizon") && svg.contains("logical"));
        assert!(svg.contains("SR by attribute"));
        let bar_fill = "fill=\"#4C78A8\"";
        assert_eq!(svg.matches(bar_fill).count(), 1, "{svg}");
        assert_eq!(interval_bars("SR by attribute", &bars), Ok(svg));
    }

    #[test]
    fn a_lone_bar_is_drawn_with_a_positive_height() {
        let bars = [Bar {
            label: "train".into(),
            value: estimate(0.5),
        }];
        let svg = interval_bars("SR by split", &bars).expect("chart");
        assert_eq!(svg.matches("fill=\"#4C78A8\"").count(), 1, "{svg}");
        assert!(!svg.contains("height=\"-"), "{svg}");
    }

    #[test]
    fn a_histogram_counts_values_into_their_bins() {
        let svg = histogram("rounds", "rounds used", &[1, 1, 3, 99], 4, &|i| {
            i.to_string()
        })
        .expect("chart");
        // bins 1 (2 trials), 3 (1) and 4 (99, clamped): three bars drawn, empty bins none.
        assert_eq!(svg.matches("fill=\"#4C78A8\"").count(), 3, "{svg}");
        assert!(histogram("empty", "x", &[], 0, &|i| i.to_string()).is_ok());
        let values: Vec<usize> = (0..200).map(|i| i % 7).collect();
        let draw = || histogram("order", "x", &values, 6, &|i| i.to_string());
        assert_eq!(draw(), draw(), "the same bytes each time");
    }
}
