//! The one table renderer of the project: a [`Table`] of text cells, written as Markdown
//! (report.md, summary.md), as HTML (report.html, summary.html) or as aligned plain text
//! (the check table of `orchestrator run --check`, perf-harness's figures).

use std::fmt::Write as _;

use fmi2_model::escape;

/// A cell: its text, shown as code or not, and a CSS class for the HTML (pass/fail colouring).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Cell {
    pub text: String,
    /// Markdown `` `text` ``, HTML `<code>text</code>`.
    pub code: bool,
    pub class: Option<&'static str>,
}

impl Cell {
    /// A cell shown as code.
    pub fn code(text: &str) -> Cell {
        Cell {
            text: text.to_owned(),
            code: true,
            class: None,
        }
    }
}

impl From<String> for Cell {
    fn from(text: String) -> Self {
        Cell {
            text,
            ..Cell::default()
        }
    }
}

impl From<&str> for Cell {
    fn from(text: &str) -> Self {
        Cell::from(text.to_owned())
    }
}

/// How the cells of a column sit in the plain-text rendering.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    Left,
    Right,
}

/// One column of the plain-text rendering: its alignment and its least width (in chars).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    pub align: Align,
    pub min_width: usize,
}

impl Column {
    pub const fn left(min_width: usize) -> Column {
        Column {
            align: Align::Left,
            min_width,
        }
    }
    pub const fn right(min_width: usize) -> Column {
        Column {
            align: Align::Right,
            min_width,
        }
    }
}

/// A table: a head (possibly empty) and rows of cells.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Table {
    head: Vec<String>,
    rows: Vec<Vec<Cell>>,
    /// The HTML `id` of the table.
    id: Option<String>,
}

impl Table {
    /// A table with these column heads (none: a plain-text table without a head line).
    pub fn new(head: &[&str]) -> Table {
        Table {
            head: head.iter().map(|s| s.to_string()).collect(),
            ..Table::default()
        }
    }

    /// The same table with an HTML `id`.
    pub fn with_id(mut self, id: &str) -> Table {
        self.id = Some(id.to_owned());
        self
    }

    /// Whether the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    pub fn row(&mut self, cells: Vec<Cell>) {
        self.rows.push(cells);
    }

    /// A row of two plain cells: a name and its value.
    pub fn pair(&mut self, name: &str, value: String) {
        self.row(vec![name.into(), value.into()]);
    }

    /// GitHub Markdown: `| a | b |`, `|---|---|`, then the rows; a `|` in a plain cell is
    /// escaped, a code cell is written between backticks.
    pub fn markdown(&self) -> String {
        let esc = |s: &str| s.replace('|', "\\|");
        let mut out = String::new();
        let head: Vec<String> = self.head.iter().map(|h| esc(h)).collect();
        let _ = writeln!(out, "| {} |", head.join(" | "));
        let _ = writeln!(out, "|{}|", vec!["---"; self.head.len()].join("|"));
        for r in &self.rows {
            let cells: Vec<String> = r
                .iter()
                .map(|c| {
                    if c.code {
                        format!("`{}`", c.text)
                    } else {
                        esc(&c.text)
                    }
                })
                .collect();
            let _ = writeln!(out, "| {} |", cells.join(" | "));
        }
        out
    }

    /// HTML: `<table>` with a `<thead>` and a `<tbody>`, every text escaped.
    pub fn html(&self) -> String {
        let mut out = match &self.id {
            Some(id) => format!("<table id=\"{}\">\n<thead><tr>", escape(id)),
            None => String::from("<table>\n<thead><tr>"),
        };
        for h in &self.head {
            let _ = write!(out, "<th>{}</th>", escape(h));
        }
        out.push_str("</tr></thead>\n<tbody>\n");
        for r in &self.rows {
            out.push_str("<tr>");
            for c in r {
                match c.class {
                    Some(cl) => {
                        let _ = write!(out, "<td class=\"{cl}\">");
                    }
                    None => out.push_str("<td>"),
                }
                if c.code {
                    let _ = write!(out, "<code>{}</code></td>", escape(&c.text));
                } else {
                    let _ = write!(out, "{}</td>", escape(&c.text));
                }
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody>\n</table>\n");
        out
    }

    /// Aligned plain text, one line per row (after the head's, when there is a head): each
    /// line starts with `indent`, columns are `gap` apart and as wide as their widest cell
    /// (at least `columns[j].min_width`; a column not in `columns` is left-aligned). A row's
    /// empty cells at its end are left out and its last cell is not padded, so that no
    /// line ends in spaces.
    pub fn text(&self, columns: &[Column], indent: &str, gap: &str) -> String {
        let head: Vec<Cell> = self.head.iter().map(|h| Cell::from(h.as_str())).collect();
        let lines: Vec<&[Cell]> = (!self.head.is_empty())
            .then_some(head.as_slice())
            .into_iter()
            .chain(self.rows.iter().map(Vec::as_slice))
            .collect();
        let column = |j: usize| columns.get(j).copied().unwrap_or(Column::left(0));
        let ncols = lines.iter().map(|l| l.len()).max().unwrap_or(0);
        let widths: Vec<usize> = (0..ncols)
            .map(|j| {
                lines
                    .iter()
                    .filter_map(|l| l.get(j))
                    .map(|c| c.text.chars().count())
                    .max()
                    .unwrap_or(0)
                    .max(column(j).min_width)
            })
            .collect();
        let mut out = String::new();
        for cells in lines {
            let n = cells
                .iter()
                .rposition(|c| !c.text.is_empty())
                .map_or(0, |k| k + 1);
            out.push_str(indent);
            for (j, c) in cells[..n].iter().enumerate() {
                if j > 0 {
                    out.push_str(gap);
                }
                let w = widths[j];
                let last = j + 1 == n;
                let _ = match column(j).align {
                    Align::Right => write!(out, "{:>w$}", c.text),
                    Align::Left if last => write!(out, "{}", c.text),
                    Align::Left => write!(out, "{:<w$}", c.text),
                };
            }
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        let mut t = Table::new(&["name", "value"]);
        t.pair("a|b", "<1 & 'x'>".into());
        t.row(vec![
            Cell::code("c|d"),
            Cell {
                text: "PASS".into(),
                code: false,
                class: Some("pass"),
            },
        ]);
        t
    }

    #[test]
    fn markdown_escapes_pipes_in_plain_cells_and_writes_code_between_backticks() {
        assert_eq!(
            sample().markdown(),
            "| name | value |\n|---|---|\n| a\\|b | <1 & 'x'> |\n| `c|d` | PASS |\n"
        );
    }

    #[test]
    fn html_escapes_every_text_and_keeps_the_id_and_classes() {
        assert_eq!(
            sample().with_id("claims").html(),
            "<table id=\"claims\">\n<thead><tr><th>name</th><th>value</th></tr></thead>\n<tbody>\n\
             <tr><td>a|b</td><td>&lt;1 &amp; &apos;x&apos;&gt;</td></tr>\n\
             <tr><td><code>c|d</code></td><td class=\"pass\">PASS</td></tr>\n</tbody>\n</table>\n"
        );
    }

    #[test]
    fn text_columns_are_as_wide_as_their_widest_cell_and_lines_end_without_spaces() {
        let mut t = Table::new(&[]);
        t.row(vec!["long name".into(), "1.5".into(), "PASS".into(), "".into()]);
        t.row(vec!["x".into(), "-20.25".into(), "n/a".into(), "(why)".into()]);
        let cols = [Column::left(0), Column::right(8), Column::left(0)];
        assert_eq!(
            t.text(&cols, "  ", "  "),
            "  long name       1.5  PASS\n  x            -20.25  n/a   (why)\n"
        );
    }

    #[test]
    fn a_text_table_with_a_head_aligns_it_with_the_rows() {
        let mut t = Table::new(&["k", "value"]);
        t.pair("key", "1".into());
        assert_eq!(
            t.text(&[Column::left(0), Column::right(0)], "", " "),
            "k   value\nkey     1\n"
        );
    }
}
