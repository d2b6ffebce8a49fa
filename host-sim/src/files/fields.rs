//! A TOML table read one field at a time, for the tables whose `kind`
//! decides their other fields (a fault, a motion).
//!
//! serde's internally tagged enums (`#[serde(tag = "kind")]`) and
//! flattened fields read the whole table into a buffer before its fields,
//! and a wrong type inside then reports `invalid type: string "x",
//! expected f64` with the table's line but no field. Read through
//! [`Fields`], every error names its field: `probability: invalid type:
//! string "x", expected f64`, `unknown field `bitz`, expected one of
//! `probability`, `bits``, `missing field `from_s``.

use serde::Deserializer;
use serde::de::{DeserializeOwned, MapAccess, Visitor};

/// The fields of one table, taken one by one.
#[derive(Debug, Default)]
pub struct Fields {
    table: toml::Table,
    taken: Vec<&'static str>,
}

impl Fields {
    /// Reads the table `deserializer` holds and builds a `T` of its fields
    /// with `build`, refusing any field `build` did not take. The error is
    /// raised while the table is read, so that it carries the table's line.
    pub fn read<'de, D, T>(
        deserializer: D,
        build: impl FnOnce(&mut Fields) -> Result<T, String>,
    ) -> Result<T, D::Error>
    where
        D: Deserializer<'de>,
    {
        deserializer.deserialize_map(TableVisitor(build))
    }

    /// Takes field `key`, which must be there.
    pub fn take<T: DeserializeOwned>(&mut self, key: &'static str) -> Result<T, String> {
        self.optional(key)?
            .ok_or_else(|| match self.table.keys().find(|found| close(found, key)) {
                Some(found) => format!("missing field `{key}` (`{found}` is not a field here)"),
                None => format!("missing field `{key}`"),
            })
    }

    /// Takes field `key`, or `T`'s default where it is absent.
    pub fn take_or_default<T: DeserializeOwned + Default>(
        &mut self,
        key: &'static str,
    ) -> Result<T, String> {
        Ok(self.optional(key)?.unwrap_or_default())
    }

    fn optional<T: DeserializeOwned>(&mut self, key: &'static str) -> Result<Option<T>, String> {
        self.taken.push(key);
        self.table
            .remove(key)
            .map(|value| {
                value
                    .try_into()
                    .map_err(|e| format!("{key}: {}", e.to_string().trim_end()))
            })
            .transpose()
    }

    /// Refuses a field nobody took: a misspelt or foreign one.
    pub fn finish(self) -> Result<(), String> {
        match self.table.keys().next() {
            None => Ok(()),
            Some(unknown) => {
                let expected: Vec<String> = self.taken.iter().map(|k| format!("`{k}`")).collect();
                Err(format!(
                    "unknown field `{unknown}`, expected one of {}",
                    expected.join(", ")
                ))
            }
        }
    }
}

/// The error of an unknown `kind`.
pub fn unknown_kind(kind: &str, kinds: &[&str]) -> String {
    let kinds: Vec<String> = kinds.iter().map(|k| format!("`{k}`")).collect();
    format!(
        "kind: unknown kind `{kind}`, expected one of {}",
        kinds.join(", ")
    )
}

/// Collects the table's entries, then builds from them inside `visit_map`.
struct TableVisitor<F>(F);

impl<'de, T, F> Visitor<'de> for TableVisitor<F>
where
    F: FnOnce(&mut Fields) -> Result<T, String>,
{
    type Value = T;

    fn expecting(&self, formatter: &mut core::fmt::Formatter) -> core::fmt::Result {
        formatter.write_str("a table")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<T, A::Error> {
        let mut fields = Fields::default();
        while let Some((key, value)) = map.next_entry::<String, toml::Value>()? {
            fields.table.insert(key, value);
        }
        let built = (self.0)(&mut fields).map_err(serde::de::Error::custom)?;
        fields.finish().map_err(serde::de::Error::custom)?;
        Ok(built)
    }
}

/// True when `a` is within two edits (insertions, deletions,
/// substitutions) of `b`: a misspelling of it.
fn close(a: &str, b: &str) -> bool {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, &ca) in a.iter().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != cb));
            diagonal = above;
        }
    }
    row[b.len()] <= 2
}

#[cfg(test)]
mod tests {
    use super::close;

    #[test]
    fn misspellings_are_close_and_other_words_are_not() {
        assert!(close("probabilty", "probability"));
        assert!(close("from_sx", "from_s"));
        assert!(close("to_s", "to_s"));
        assert!(!close("channel", "probability"));
        assert!(!close("kind", "from_s"));
    }
}
