//! A small document model written out twice: as Markdown beside its PNG files, and as one
//! self-contained HTML page with the images embedded as base64 data URIs.

use std::fmt::Write;
use std::path::Path;

/// A piece of a report.
#[derive(Clone, Debug, PartialEq)]
pub enum Block {
    /// A heading of level 1 to 3.
    Heading(u8, String),
    /// A paragraph of plain text.
    Para(String),
    /// A bulleted list of plain-text items.
    List(Vec<String>),
    /// A table: header cells, then rows.
    Table(Vec<String>, Vec<Vec<String>>),
    /// An image file (name relative to the run folder) with its caption.
    Image(String, String),
    /// Text included as it is: Markdown in the `.md`, preformatted in the `.html`.
    Verbatim(String),
    /// A link to a file (relative to the run folder) with its text.
    Link(String, String),
}

/// Markdown text of `blocks`.
pub fn markdown(blocks: &[Block]) -> String {
    let mut s = String::new();
    for b in blocks {
        match b {
            Block::Heading(level, text) => {
                let _ = writeln!(s, "{} {text}\n", "#".repeat(*level as usize));
            }
            Block::Para(text) => {
                let _ = writeln!(s, "{text}\n");
            }
            Block::List(items) => {
                for i in items {
                    let _ = writeln!(s, "- {i}");
                }
                s.push('\n');
            }
            Block::Table(head, rows) => {
                let cell = |c: &String| c.replace('|', "\\|");
                let _ = writeln!(
                    s,
                    "| {} |",
                    head.iter().map(cell).collect::<Vec<_>>().join(" | ")
                );
                let _ = writeln!(s, "|{}", "---|".repeat(head.len()));
                for r in rows {
                    let _ = writeln!(
                        s,
                        "| {} |",
                        r.iter().map(cell).collect::<Vec<_>>().join(" | ")
                    );
                }
                s.push('\n');
            }
            Block::Image(file, caption) => {
                let _ = writeln!(s, "![{caption}]({file})\n\n*{caption}*\n");
            }
            Block::Verbatim(text) => {
                let _ = writeln!(s, "{}\n", text.trim_end());
            }
            Block::Link(href, text) => {
                let _ = writeln!(s, "[{text}]({href})\n");
            }
        }
    }
    s
}

/// Escapes text for HTML.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            _ => s.push(c),
        }
    }
    s
}

/// One self-contained HTML page of `blocks`; images are read from `dir` and embedded.
pub fn html(title: &str, blocks: &[Block], dir: &Path) -> Result<String, String> {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{}</title>\n<style>\n\
         body {{ font-family: sans-serif; max-width: 1250px; margin: 2em auto; padding: 0 1em; \
         color: #222; }}\n\
         table {{ border-collapse: collapse; margin: 1em 0; }}\n\
         th, td {{ border: 1px solid #bbb; padding: 0.3em 0.6em; text-align: left; }}\n\
         th {{ background: #eee; }}\n\
         figure {{ margin: 1.5em 0; }} img {{ max-width: 100%; }}\n\
         figcaption {{ font-style: italic; color: #444; }}\n\
         pre {{ background: #f6f6f6; padding: 0.8em; white-space: pre-wrap; }}\n\
         </style>\n</head>\n<body>\n",
        escape(title)
    );
    for b in blocks {
        match b {
            Block::Heading(level, text) => {
                let _ = writeln!(s, "<h{level}>{}</h{level}>", escape(text));
            }
            Block::Para(text) => {
                let _ = writeln!(s, "<p>{}</p>", escape(text));
            }
            Block::List(items) => {
                s.push_str("<ul>\n");
                for i in items {
                    let _ = writeln!(s, "<li>{}</li>", escape(i));
                }
                s.push_str("</ul>\n");
            }
            Block::Table(head, rows) => {
                s.push_str("<table>\n<tr>");
                for h in head {
                    let _ = write!(s, "<th>{}</th>", escape(h));
                }
                s.push_str("</tr>\n");
                for r in rows {
                    s.push_str("<tr>");
                    for c in r {
                        let _ = write!(s, "<td>{}</td>", escape(c));
                    }
                    s.push_str("</tr>\n");
                }
                s.push_str("</table>\n");
            }
            Block::Image(file, caption) => {
                let path = dir.join(file);
                let bytes = std::fs::read(&path)
                    .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                let _ = writeln!(
                    s,
                    "<figure><img alt=\"{0}\" src=\"data:image/png;base64,{1}\">\
                     <figcaption>{0}</figcaption></figure>",
                    escape(caption),
                    base64(&bytes)
                );
            }
            Block::Verbatim(text) => {
                let _ = writeln!(s, "<pre>{}</pre>", escape(text.trim_end()));
            }
            Block::Link(href, text) => {
                let _ = writeln!(
                    s,
                    "<p><a href=\"{}\">{}</a></p>",
                    escape(href),
                    escape(text)
                );
            }
        }
    }
    s.push_str("</body>\n</html>\n");
    Ok(s)
}

/// Standard base64 (RFC 4648, with `=` padding) of `bytes`.
pub fn base64(bytes: &[u8]) -> String {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_4648_test_vectors() {
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), coded);
        }
        assert_eq!(base64(&[0xff, 0xfe, 0x00]), "//4A");
    }

    #[test]
    fn text_is_escaped_in_html_and_tables_keep_their_pipes_in_markdown() {
        let blocks = vec![
            Block::Heading(1, "a < b".into()),
            Block::Table(vec!["x|y".into()], vec![vec!["1".into()]]),
        ];
        let md = markdown(&blocks);
        assert!(md.contains("# a < b") && md.contains("x\\|y"));
        let h = html("t", &blocks, Path::new(".")).unwrap();
        assert!(h.contains("<h1>a &lt; b</h1>"));
    }
}
