//! `name_dict.txt`, the original's alias table: groups of three lines
//!
//! ```text
//! 013_apple:
//! apple/red_apple
//!
//! ```
//!
//! (the canonical name followed by `:`, the aliases separated by `/`, a blank line).
//!
//! Two readings are kept:
//! - the **reference** dictionary, built exactly as the authors' notebooks build it (every third
//!   line is a canonical name, the next line its aliases, keys compared verbatim and
//!   case-sensitively, a later alias silently overriding an earlier one, the canonical name
//!   itself *not* a key unless it is also listed as an alias);
//! - the **corrected** table: the groups checked line by line (malformed lines become
//!   [`Problem`]s), names compared after [`normalize`] (case, spacing, `_`/`-`), a canonical name
//!   standing for itself, and an alias listed under several canonical names kept with all of them
//!   ([`SharedAlias`]) and resolved by [`NameDict::resolve`].

use super::Problem;
use homie_plugin_api::text::normalize;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

/// One group of the file: a canonical name and its aliases.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AliasGroup {
    /// The canonical name (a ReplicaCAD object, piece of furniture or place).
    pub canonical: String,
    /// The aliases, trimmed, without empty entries or repeats, in file order.
    pub aliases: Vec<String>,
    /// Line of the `canonical:` line.
    pub line: usize,
}

/// An alias listed under more than one canonical name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SharedAlias {
    /// The alias as first written.
    pub alias: String,
    /// The canonical names listing it, in file order.
    pub canonicals: Vec<String>,
    /// What the original's dictionary maps it to (the last listing), if it holds it verbatim.
    pub original: Option<String>,
    /// Line of the last alias line listing it.
    pub line: usize,
}

/// How a name was resolved by the corrected table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Resolution {
    /// The name is a canonical name, or an alias of exactly one.
    Unique(String),
    /// The name is an alias of several canonical names; `chosen` is the one used.
    Ambiguous {
        /// The canonical name used.
        chosen: String,
        /// Every canonical name listing the alias, in file order.
        candidates: Vec<String>,
    },
    /// The name is neither a canonical name nor an alias; its normalized form is used.
    Unknown(String),
}

impl Resolution {
    /// The canonical name to compare with.
    pub fn name(&self) -> &str {
        match self {
            Resolution::Unique(name) | Resolution::Unknown(name) => name,
            Resolution::Ambiguous { chosen, .. } => chosen,
        }
    }

    /// What to report about resolving `name` in a keypath or expert path: nothing for a unique
    /// name, the choice made for a shared alias, the fallback for an unknown name.
    pub fn note(&self, name: &str) -> Option<String> {
        match self {
            Resolution::Unique(_) => None,
            Resolution::Ambiguous { chosen, candidates } => Some(format!(
                "`{name}` is an alias of {}; taken as `{chosen}` (the original's choice)",
                candidates.join(", ")
            )),
            Resolution::Unknown(n) => {
                Some(format!("`{name}` is not in the alias file; kept as `{n}`"))
            }
        }
    }
}

/// Whether a table entry is the canonical name itself or one of its aliases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Name,
    Alias,
}

/// A parsed `name_dict.txt`.
#[derive(Debug, Clone, Default)]
pub struct NameDict {
    /// The file it was read from.
    pub file: PathBuf,
    /// The well-formed groups, in file order (a canonical name appearing twice is merged).
    pub groups: Vec<AliasGroup>,
    /// Malformed lines, in file order.
    pub problems: Vec<Problem>,
    /// The original's dictionary: alias → canonical, verbatim keys.
    reference: HashMap<String, String>,
    /// Normalized name → (kind, canonical) in file order.
    table: BTreeMap<String, Vec<(Kind, String)>>,
    /// Line of the last alias line listing each normalized alias.
    alias_lines: BTreeMap<String, (String, usize)>,
}

impl NameDict {
    /// Reads and parses a file; only an unreadable file is an error.
    pub fn read(path: &Path) -> Result<NameDict, super::EmmoeError> {
        let text = super::read_text(path).map_err(|message| super::EmmoeError::Read {
            path: path.to_path_buf(),
            message,
        })?;
        Ok(NameDict::parse(path, &text))
    }

    /// Parses the text of `file`. Never fails: malformed lines are recorded in
    /// [`NameDict::problems`] and skipped.
    pub fn parse(file: &Path, text: &str) -> NameDict {
        let mut dict = NameDict {
            file: file.to_path_buf(),
            ..NameDict::default()
        };
        dict.build_reference(text);
        dict.build_groups(text);
        dict
    }

    /// The original's loop, verbatim: `for i in range(0, len(lines), 3)`, value =
    /// `lines[i].strip().strip(':')`, keys = `lines[i + 1].strip().split('/')`. The original
    /// crashes when a group has no alias line; that is reported and the loop stops.
    fn build_reference(&mut self, text: &str) {
        let lines: Vec<&str> = text.split('\n').collect();
        let mut i = 0;
        while i < lines.len() {
            let value = lines[i].trim().trim_matches(':').to_string();
            let Some(keys) = lines.get(i + 1) else {
                self.problems.push(Problem::new(
                    &self.file,
                    i + 1,
                    "aliases",
                    "the last group has no alias line; the original's loader would crash here \
                     (IndexError), so its dictionary stops before this group",
                ));
                break;
            };
            for key in keys.trim().split('/') {
                self.reference.insert(key.to_string(), value.clone());
            }
            i += 3;
        }
    }

    /// The checked reading: `canonical:` / aliases / blank, with resynchronisation after a
    /// malformed line.
    fn build_groups(&mut self, text: &str) {
        let lines: Vec<&str> = text.lines().collect();
        let mut i = 0;
        let mut index: BTreeMap<String, usize> = BTreeMap::new();
        while i < lines.len() {
            let line_no = i + 1;
            let head = lines[i].trim();
            if head.is_empty() {
                self.problems.push(Problem::new(
                    &self.file,
                    line_no,
                    "canonical",
                    "blank line where a `name:` line was expected (the original reads the file \
                     in groups of exactly three lines, so every later group is misread)",
                ));
                i += 1;
                continue;
            }
            let Some(canonical) = head.strip_suffix(':').map(str::trim) else {
                self.problems.push(Problem::new(
                    &self.file,
                    line_no,
                    "canonical",
                    format!("expected `name:`, found `{head}`; line skipped"),
                ));
                i += 1;
                continue;
            };
            if canonical.is_empty() || canonical.contains('/') {
                self.problems.push(Problem::new(
                    &self.file,
                    line_no,
                    "canonical",
                    format!("`{head}` is not a name; group skipped"),
                ));
                i += 1;
                continue;
            }
            i += 1;
            let mut aliases: Vec<String> = Vec::new();
            let mut alias_line = 0;
            match lines.get(i).map(|l| l.trim()) {
                None => self.problems.push(Problem::new(
                    &self.file,
                    line_no,
                    "aliases",
                    format!("`{canonical}:` is the last line; its alias line is missing"),
                )),
                Some(next) if next.ends_with(':') && !next.contains('/') => {
                    self.problems.push(Problem::new(
                        &self.file,
                        i + 1,
                        "aliases",
                        format!(
                            "`{next}` looks like the next group's name: the alias line of \
                             `{canonical}` is missing"
                        ),
                    ));
                }
                Some(next) => {
                    alias_line = i + 1;
                    for alias in next.split('/').map(str::trim) {
                        if alias.is_empty() {
                            if !next.is_empty() {
                                self.problems.push(Problem::new(
                                    &self.file,
                                    alias_line,
                                    "aliases",
                                    format!("empty alias in `{next}` ignored"),
                                ));
                            }
                            continue;
                        }
                        if !aliases.iter().any(|a| a == alias) {
                            aliases.push(alias.to_string());
                        }
                    }
                    i += 1;
                    match lines.get(i).map(|l| l.trim()) {
                        None => {}
                        Some("") => i += 1,
                        Some(other) => self.problems.push(Problem::new(
                            &self.file,
                            i + 1,
                            "blank",
                            format!(
                                "expected a blank line after the aliases of `{canonical}`, found \
                                 `{other}` (the original misreads every later group)"
                            ),
                        )),
                    }
                }
            }
            self.add_group(canonical, aliases, line_no, alias_line, &mut index);
        }
    }

    fn add_group(
        &mut self,
        canonical: &str,
        aliases: Vec<String>,
        line: usize,
        alias_line: usize,
        index: &mut BTreeMap<String, usize>,
    ) {
        let slot = match index.get(canonical) {
            Some(&slot) => {
                self.problems.push(Problem::new(
                    &self.file,
                    line,
                    "canonical",
                    format!(
                        "`{canonical}` already has a group at line {}; the aliases are merged",
                        self.groups.get(slot).map_or(0, |g| g.line)
                    ),
                ));
                slot
            }
            None => {
                index.insert(canonical.to_string(), self.groups.len());
                self.groups.push(AliasGroup {
                    canonical: canonical.to_string(),
                    aliases: Vec::new(),
                    line,
                });
                self.push(canonical, Kind::Name, canonical);
                self.groups.len() - 1
            }
        };
        for alias in aliases {
            self.push(&alias, Kind::Alias, canonical);
            self.alias_lines
                .insert(normalize(&alias), (alias.clone(), alias_line));
            if let Some(group) = self.groups.get_mut(slot)
                && !group.aliases.contains(&alias)
            {
                group.aliases.push(alias);
            }
        }
    }

    fn push(&mut self, name: &str, kind: Kind, canonical: &str) {
        let entries = self.table.entry(normalize(name)).or_default();
        if !entries.iter().any(|(k, c)| *k == kind && c == canonical) {
            entries.push((kind, canonical.to_string()));
        }
    }

    /// The original's lookup: exact key, case-sensitive; `None` where the original raises
    /// `KeyError`.
    pub fn reference_get(&self, name: &str) -> Option<&str> {
        self.reference.get(name).map(String::as_str)
    }

    /// The canonical names `name` can stand for: itself when it is a canonical name, otherwise
    /// every canonical name listing it as an alias (file order). Compared after [`normalize`].
    pub fn candidates(&self, name: &str) -> Vec<&str> {
        let Some(entries) = self.table.get(&normalize(name)) else {
            return Vec::new();
        };
        let Some(best) = entries.iter().map(|(k, _)| *k).min() else {
            return Vec::new();
        };
        entries
            .iter()
            .filter(|(k, _)| *k == best)
            .map(|(_, c)| c.as_str())
            .collect()
    }

    /// Resolves `name` for corrected scoring and import. A shared alias resolves to the first
    /// candidate (in file order) found in `prefer` — the canonical names the task's keypaths use,
    /// so `can` counts as the task's `short_can` — and otherwise to the last candidate, as in the
    /// original. An unknown name resolves to its normalized form.
    pub fn resolve(&self, name: &str, prefer: &BTreeSet<String>) -> Resolution {
        let candidates = self.candidates(name);
        match candidates.as_slice() {
            [] => Resolution::Unknown(normalize(name)),
            [one] => Resolution::Unique(one.to_string()),
            [.., last] => {
                let chosen = candidates
                    .iter()
                    .find(|c| prefer.contains(**c))
                    .unwrap_or(last)
                    .to_string();
                Resolution::Ambiguous {
                    chosen,
                    candidates: candidates.iter().map(|c| c.to_string()).collect(),
                }
            }
        }
    }

    /// Every alias listed under more than one canonical name (compared after [`normalize`]), in
    /// order of the normalized alias.
    pub fn shared(&self) -> Vec<SharedAlias> {
        self.table
            .iter()
            .filter_map(|(key, entries)| {
                let canonicals: Vec<String> = entries
                    .iter()
                    .filter(|(k, _)| *k == Kind::Alias)
                    .map(|(_, c)| c.clone())
                    .collect();
                if canonicals.len() < 2 {
                    return None;
                }
                let (alias, line) = self
                    .alias_lines
                    .get(key)
                    .cloned()
                    .unwrap_or_else(|| (key.clone(), 0));
                Some(SharedAlias {
                    original: self.reference_get(&alias).map(str::to_string),
                    alias,
                    canonicals,
                    line,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "frl_apartment_refrigerator:\nfridge/refrigerator\n\nfridge:\nfridge/refrigerator\n\n007_tuna_fish_can:\nfish_can/can/short_can\n\n010_potted_meat_can:\ngreen_can/can/meat_can\n\n006_mustard_bottle:\n\n\nfrl_apartment_tv_screen:\nTV/tv\n\nkitchen_counter:\nkitchen counter/drawer\n";

    fn parse(text: &str) -> NameDict {
        NameDict::parse(Path::new("name_dict.txt"), text)
    }

    #[test]
    fn good_file_has_groups_and_no_problems() {
        let dict = parse(GOOD);
        assert!(dict.problems.is_empty(), "{:?}", dict.problems);
        let names: Vec<&str> = dict.groups.iter().map(|g| g.canonical.as_str()).collect();
        assert_eq!(
            names,
            [
                "frl_apartment_refrigerator",
                "fridge",
                "007_tuna_fish_can",
                "010_potted_meat_can",
                "006_mustard_bottle",
                "frl_apartment_tv_screen",
                "kitchen_counter"
            ]
        );
        assert_eq!(dict.groups[2].aliases, ["fish_can", "can", "short_can"]);
        assert_eq!(dict.groups[2].line, 7);
        assert!(dict.groups[4].aliases.is_empty());
    }

    #[test]
    fn reference_lookup_is_verbatim_and_later_aliases_override() {
        let dict = parse(GOOD);
        assert_eq!(dict.reference_get("can"), Some("010_potted_meat_can"));
        assert_eq!(dict.reference_get("short_can"), Some("007_tuna_fish_can"));
        assert_eq!(dict.reference_get("fridge"), Some("fridge"));
        assert_eq!(dict.reference_get("TV"), Some("frl_apartment_tv_screen"));
        assert_eq!(dict.reference_get("Fridge"), None, "case-sensitive");
        assert_eq!(
            dict.reference_get("007_tuna_fish_can"),
            None,
            "a canonical name is no key of its own"
        );
        // An empty alias line maps the empty string, as in the original.
        assert_eq!(dict.reference_get(""), Some("006_mustard_bottle"));
    }

    #[test]
    fn corrected_lookup_normalizes_and_keeps_shared_aliases() {
        let dict = parse(GOOD);
        assert_eq!(dict.candidates("Kitchen Counter"), ["kitchen_counter"]);
        assert_eq!(dict.candidates("tv"), ["frl_apartment_tv_screen"]);
        assert_eq!(
            dict.candidates("FRIDGE"),
            ["fridge"],
            "a name beats aliases"
        );
        assert_eq!(
            dict.candidates("can"),
            ["007_tuna_fish_can", "010_potted_meat_can"]
        );
        let none = BTreeSet::new();
        assert_eq!(
            dict.resolve("can", &none),
            Resolution::Ambiguous {
                chosen: "010_potted_meat_can".into(),
                candidates: vec!["007_tuna_fish_can".into(), "010_potted_meat_can".into()],
            }
        );
        let prefer: BTreeSet<String> = ["007_tuna_fish_can".to_string()].into();
        assert_eq!(dict.resolve("can", &prefer).name(), "007_tuna_fish_can");
        assert_eq!(
            dict.resolve("Couch", &none),
            Resolution::Unknown("couch".into())
        );
        let shared = dict.shared();
        let aliases: Vec<&str> = shared.iter().map(|s| s.alias.as_str()).collect();
        assert_eq!(aliases, ["can", "fridge", "refrigerator"]);
        assert_eq!(shared[0].original.as_deref(), Some("010_potted_meat_can"));
        assert_eq!(shared[0].line, 11);
    }

    fn problem_at(text: &str, line: usize, field: &str, part: &str) {
        let dict = parse(text);
        assert!(
            dict.problems.iter().any(|p| p.line == line
                && p.field == field
                && p.message.contains(part)
                && p.file == Path::new("name_dict.txt")),
            "no problem at line {line} field {field} containing {part}: {:?}",
            dict.problems
        );
    }

    #[test]
    fn malformed_groups_name_line_and_field() {
        // A name line without the colon.
        problem_at(
            "apple\napple/red_apple\n\n",
            1,
            "canonical",
            "expected `name:`",
        );
        // An extra blank line between groups.
        problem_at("a:\nx\n\n\nb:\ny\n", 4, "canonical", "blank line");
        // A missing blank line.
        problem_at("a:\nx\nb:\ny\n", 3, "blank", "expected a blank line");
        // A missing alias line.
        problem_at("a:\nb:\ny\n", 2, "aliases", "alias line of `a` is missing");
        // The file ends after a name.
        problem_at("a:\nx\n\nb:", 4, "aliases", "alias line is missing");
        // An empty alias inside the list.
        problem_at("a:\nx//y\n\n", 2, "aliases", "empty alias");
        // The same canonical name twice.
        problem_at("a:\nx\n\na:\ny\n\n", 4, "canonical", "already has a group");
        // Not a name at all.
        problem_at("a/b:\nx\n\n", 1, "canonical", "not a name");
    }

    #[test]
    fn recovery_keeps_later_groups() {
        let dict = parse("a:\nx\nb:\ny\n\nc:\nz\n\n");
        let names: Vec<&str> = dict.groups.iter().map(|g| g.canonical.as_str()).collect();
        assert_eq!(names, ["a", "b", "c"]);
        // The original misreads the same file: `y` and `z` become names of the empty key.
        assert_eq!(dict.reference_get("x"), Some("a"));
        assert_eq!(dict.reference_get("y"), None);
        assert_eq!(dict.reference_get("z"), None);
        assert_eq!(dict.reference_get(""), Some("z"));
    }

    #[test]
    fn the_original_crash_is_reported() {
        // A blank line after the last group is enough: four lines, and `lines[4]` is missing.
        let dict = parse("a:\nx\n\n");
        assert!(
            dict.problems
                .iter()
                .any(|p| p.field == "aliases" && p.message.contains("IndexError")),
            "{:?}",
            dict.problems
        );
    }
}
