//! A pass over RON text that finds a key given twice in one map or struct. The serde readers
//! keep the last of two equal keys of a map without a word (a shape defined twice, `kn` given
//! twice in a law's parameters), so the text is scanned before it is parsed.

use std::collections::HashMap;

/// A key written twice in one map or struct.
#[derive(Clone, Debug, PartialEq)]
pub struct DuplicateKey {
    /// The key, without quotes.
    pub key: String,
    /// Line and column (1-based) of its second occurrence.
    pub at: (usize, usize),
    /// Line of its first occurrence.
    pub first_line: usize,
}

#[derive(Clone, Copy, PartialEq)]
enum Token {
    Open,
    Close,
    Comma,
    Colon,
    /// An identifier, number or string: a possible key.
    Atom,
}

/// One open bracket: the keys seen in it (with their line), whether it can hold keys (a struct
/// or a map, not a list), and whether the next atom stands where a key would.
struct Frame {
    keys: HashMap<String, usize>,
    keyed: bool,
    expect_key: bool,
}

/// The first key that occurs twice in one `( ... )` or `{ ... }` of `text`, if any. Comments and
/// the contents of strings are skipped; text the RON parser would refuse is left to it.
pub fn find_duplicate_key(text: &str) -> Option<DuplicateKey> {
    let b = text.as_bytes();
    let (mut i, mut line, mut line_start) = (0usize, 1usize, 0usize);
    let mut frames = vec![Frame {
        keys: HashMap::new(),
        keyed: false,
        expect_key: false,
    }];
    // The last atom (text, line, column) and whether it could be a key.
    let mut pending: Option<(String, usize, usize)> = None;
    let col = |i: usize, line_start: usize| text[line_start..i].chars().count() + 1;
    while i < b.len() {
        let c = b[i];
        let (token, start) = match c {
            b'\n' => {
                line += 1;
                line_start = i + 1;
                i += 1;
                continue;
            }
            b' ' | b'\t' | b'\r' => {
                i += 1;
                continue;
            }
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                // Block comments nest in RON.
                let mut depth = 0;
                while i < b.len() {
                    if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                        depth += 1;
                        i += 2;
                    } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        if b[i] == b'\n' {
                            line += 1;
                            line_start = i + 1;
                        }
                        i += 1;
                    }
                }
                continue;
            }
            b'(' | b'[' | b'{' => (Token::Open, i),
            b')' | b']' | b'}' => (Token::Close, i),
            b',' => (Token::Comma, i),
            b':' => (Token::Colon, i),
            b'"' => {
                let start = i;
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                (Token::Atom, start)
            }
            _ => {
                let start = i;
                while i + 1 < b.len()
                    && !matches!(
                        b[i + 1],
                        b'(' | b')'
                            | b'['
                            | b']'
                            | b'{'
                            | b'}'
                            | b','
                            | b':'
                            | b'"'
                            | b' '
                            | b'\t'
                            | b'\r'
                            | b'\n'
                    )
                {
                    i += 1;
                }
                (Token::Atom, start)
            }
        };
        let end = (i + 1).min(b.len());
        let frame = frames.last_mut().expect("the outermost frame stays");
        match token {
            Token::Colon => {
                if let Some((key, l, c)) = pending.take() {
                    if let Some(&first_line) = frame.keys.get(&key) {
                        return Some(DuplicateKey {
                            key,
                            at: (l, c),
                            first_line,
                        });
                    }
                    frame.keys.insert(key, l);
                }
            }
            Token::Atom => {
                if frame.expect_key {
                    let key = text[start..end].trim_matches('"').to_string();
                    pending = Some((key, line, col(start, line_start)));
                }
                frame.expect_key = false;
            }
            Token::Open => {
                pending = None;
                frame.expect_key = false;
                // Keys may follow `(` and `{`, never `[`.
                let keyed = c != b'[';
                frames.push(Frame {
                    keys: HashMap::new(),
                    keyed,
                    expect_key: keyed,
                });
            }
            Token::Close => {
                pending = None;
                if frames.len() > 1 {
                    frames.pop();
                }
            }
            Token::Comma => {
                pending = None;
                frame.expect_key = frame.keyed;
            }
        }
        i = end;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_given_twice_is_found_where_it_is_repeated() {
        let text = "S(\n  a: 1,\n  p: (kn: 1e5, mu: 0.4, kn: 2e5),\n)";
        let d = find_duplicate_key(text).unwrap();
        assert_eq!(d.key, "kn");
        assert_eq!(d.at, (3, 25));
        assert_eq!(d.first_line, 3);
        let text = "S(shapes: {\n \"b\": Sphere(radius: 1),\n \"b\": Sphere(radius: 2)})";
        assert_eq!(find_duplicate_key(text).unwrap().at, (3, 2));
    }

    #[test]
    fn equal_keys_in_different_structs_comments_and_strings_are_not_duplicates() {
        let text = "S(a: (x: 1, y: 2), b: (x: 3, y: 4), // x: 5, x: 6\n c: \"x: 7, x: 8\", \
                    d: [(x: 1), (x: 2)], e: /* x: 1 */ (x: 1))";
        assert_eq!(find_duplicate_key(text), None);
    }
}
