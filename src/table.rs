//! Strict reading of the comma-separated tables users hand in (measured data, TST shape
//! tables). `#` comments and blank lines are skipped, the first other line is the header,
//! every row has as many fields as the header, every number is finite, and each error names
//! its line. A field in double quotes, as spreadsheets write them, is read without them (a
//! field holding a comma is not: no number does). Written by hand rather than on the `csv`
//! crate (which writes the outputs and reads them back for reports): csv's record positions
//! leave blank and comment lines out of the line count, and a user's error must name the
//! line the user sees in an editor.
use crate::error::{bail, Context, Result};

/// A parsed table: its header and its data rows, in file order.
pub struct Table<'a> {
    /// Column names, trimmed.
    pub header: Vec<String>,
    /// Line number of the header (1-based).
    pub header_line: usize,
    /// Data rows.
    pub rows: Vec<Row<'a>>,
}

/// One data row.
pub struct Row<'a> {
    /// Line number in the file (1-based).
    pub line_no: usize,
    fields: Vec<&'a str>,
}

/// A field without surrounding blanks and double quotes.
fn unquote(field: &str) -> &str {
    let f = field.trim();
    f.strip_prefix('"')
        .and_then(|g| g.strip_suffix('"'))
        .map_or(f, str::trim)
}

impl<'a> Table<'a> {
    /// Split `text` into header and rows; `None` when there is no header at all.
    pub fn parse(text: &'a str) -> Result<Option<Self>> {
        let mut table: Option<Table> = None;
        for (n, raw) in text.lines().enumerate() {
            let line_no = n + 1;
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(unquote).collect();
            let Some(t) = table.as_mut() else {
                table = Some(Table {
                    header: fields.iter().map(|s| s.to_string()).collect(),
                    header_line: line_no,
                    rows: Vec::new(),
                });
                continue;
            };
            if fields.len() != t.header.len() {
                bail!(
                    "line {line_no}: {} fields, the header has {}",
                    fields.len(),
                    t.header.len()
                );
            }
            t.rows.push(Row { line_no, fields });
        }
        Ok(table)
    }

    /// Index of an optional column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|c| c == name)
    }

    /// Index of a required column; its absence is an error naming the columns there are.
    pub fn require(&self, name: &str) -> Result<usize> {
        self.column(name).with_context(|| {
            format!(
                "line {}: the header lacks the required column `{name}` (has: {})",
                self.header_line,
                self.header.join(", ")
            )
        })
    }
}

impl<'a> Row<'a> {
    /// Field `i` as written.
    pub fn text(&self, i: usize) -> &'a str {
        self.fields[i]
    }

    /// The finite number in column `i`, called `name` in errors.
    pub fn number(&self, i: usize, name: &str) -> Result<f64> {
        let s = self.fields[i];
        let v: f64 = s
            .parse()
            .with_context(|| format!("line {}: {name} = `{s}` is not a number", self.line_no))?;
        if !v.is_finite() {
            bail!("line {}: {name} = {s} is not finite", self.line_no);
        }
        Ok(v)
    }

    /// Like [`Row::number`] for an optional column: `None` when the table has no such column
    /// or the field is empty.
    pub fn optional(&self, i: Option<usize>, name: &str) -> Result<Option<f64>> {
        match i {
            Some(i) if !self.fields[i].is_empty() => self.number(i, name).map(Some),
            _ => Ok(None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Table;

    #[test]
    fn rows_keep_their_line_numbers_and_bad_ones_are_named() {
        let t = Table::parse("# a comment\n\na, b\n1, 2\n\n3,\n")
            .unwrap()
            .unwrap();
        assert_eq!(t.header, ["a", "b"]);
        assert_eq!(t.header_line, 3);
        let lines: Vec<usize> = t.rows.iter().map(|r| r.line_no).collect();
        assert_eq!(lines, [4, 6]);
        let b = t.require("b").unwrap();
        assert_eq!(t.rows[0].number(b, "b").unwrap(), 2.0);
        assert_eq!(t.rows[1].optional(Some(b), "b").unwrap(), None);
        let e = t.rows[1].number(b, "b").unwrap_err().to_string();
        assert!(e.starts_with("line 6: b = ``"), "{e}");
        let e = t.require("c").unwrap_err().to_string();
        assert!(
            e.contains("line 3") && e.contains("`c`") && e.contains("a, b"),
            "{e}"
        );
        let e = Table::parse("a,b\n1,2,3\n").err().unwrap().to_string();
        assert_eq!(e, "line 2: 3 fields, the header has 2");
        let t = Table::parse("a\nNaN\n").unwrap().unwrap();
        let e = t.rows[0].number(0, "a").unwrap_err().to_string();
        assert_eq!(e, "line 2: a = NaN is not finite");
        assert!(Table::parse("# nothing\n").unwrap().is_none());
        // a spreadsheet's quoting
        let t = Table::parse("\"a\",\"b\"\n\"1\", 2\n").unwrap().unwrap();
        assert_eq!(t.header, ["a", "b"]);
        assert_eq!(t.rows[0].number(0, "a").unwrap(), 1.0);
    }
}
