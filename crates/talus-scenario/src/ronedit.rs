//! Span-preserving edits of RON text: parses a scenario file just enough to know where each
//! value starts and ends, so that a sweep can replace a few values (a contact law, a seed, a
//! duration) and keep everything else, comments included, byte for byte.

/// One parsed RON value and where it lies in the text (byte offsets, `start..end`).
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// First byte of the value.
    pub start: usize,
    /// One past its last byte.
    pub end: usize,
    /// What it is.
    pub kind: Kind,
}

/// The kinds of RON values the editor tells apart.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// `Name(field: value, ...)` or `(field: value, ...)`: a struct, its fields in order.
    Struct(Option<String>, Vec<(String, Node)>),
    /// `Name(value, ...)` or `(value, ...)`: a tuple or tuple variant.
    Tuple(Option<String>, Vec<Node>),
    /// `[value, ...]`.
    List(Vec<Node>),
    /// `{key: value, ...}`.
    Map(Vec<(Node, Node)>),
    /// A string literal, unescaped.
    Str(String),
    /// A number, a bare identifier, a char: kept as written.
    Atom(String),
}

impl Node {
    /// The field `name` of a struct.
    pub fn field(&self, name: &str) -> Option<&Node> {
        match &self.kind {
            Kind::Struct(_, f) => f.iter().find(|(k, _)| k == name).map(|(_, v)| v),
            _ => None,
        }
    }
    /// The items of a list (empty for anything else).
    pub fn items(&self) -> &[Node] {
        match &self.kind {
            Kind::List(v) | Kind::Tuple(_, v) => v,
            _ => &[],
        }
    }
    /// The string of a string literal.
    pub fn str(&self) -> Option<&str> {
        match &self.kind {
            Kind::Str(s) => Some(s),
            _ => None,
        }
    }
    /// The value of a number.
    pub fn number(&self) -> Option<f64> {
        match &self.kind {
            Kind::Atom(a) => a.parse().ok(),
            _ => None,
        }
    }
    /// The name of a named struct or tuple (`Lattice(...)`).
    pub fn name(&self) -> Option<&str> {
        match &self.kind {
            Kind::Struct(n, _) | Kind::Tuple(n, _) => n.as_deref(),
            _ => None,
        }
    }
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn err<T>(&self, what: &str) -> Result<T, String> {
        let line = self.s[..self.i.min(self.s.len())]
            .iter()
            .filter(|&&c| c == b'\n')
            .count()
            + 1;
        Err(format!("line {line}: {what}"))
    }
    fn skip(&mut self) {
        loop {
            while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
                self.i += 1;
            }
            if self.s[self.i..].starts_with(b"//") {
                while self.i < self.s.len() && self.s[self.i] != b'\n' {
                    self.i += 1;
                }
            } else if self.s[self.i..].starts_with(b"/*") {
                let mut depth = 0;
                while self.i < self.s.len() {
                    if self.s[self.i..].starts_with(b"/*") {
                        depth += 1;
                        self.i += 2;
                    } else if self.s[self.i..].starts_with(b"*/") {
                        depth -= 1;
                        self.i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        self.i += 1;
                    }
                }
            } else {
                return;
            }
        }
    }
    fn peek(&mut self) -> Option<u8> {
        self.skip();
        self.s.get(self.i).copied()
    }
    fn word(&mut self) -> String {
        let st = self.i;
        while self.i < self.s.len()
            && (self.s[self.i].is_ascii_alphanumeric()
                || matches!(self.s[self.i], b'_' | b'.' | b'+' | b'-'))
        {
            self.i += 1;
        }
        String::from_utf8_lossy(&self.s[st..self.i]).into_owned()
    }
    fn string(&mut self) -> Result<String, String> {
        self.i += 1;
        let mut out = Vec::new();
        while self.i < self.s.len() {
            match self.s[self.i] {
                b'"' => {
                    self.i += 1;
                    return Ok(String::from_utf8_lossy(&out).into_owned());
                }
                b'\\' => {
                    self.i += 1;
                    let c = self.s.get(self.i).copied().unwrap_or(b'\\');
                    out.push(match c {
                        b'n' => b'\n',
                        b't' => b'\t',
                        c => c,
                    });
                    self.i += 1;
                }
                c => {
                    out.push(c);
                    self.i += 1;
                }
            }
        }
        self.err("unterminated string")
    }
    fn value(&mut self) -> Result<Node, String> {
        let c = match self.peek() {
            Some(c) => c,
            None => return self.err("unexpected end of the file"),
        };
        let start = self.i;
        let kind = match c {
            b'"' => Kind::Str(self.string()?),
            b'\'' => {
                self.i += 1;
                while self.i < self.s.len() && self.s[self.i] != b'\'' {
                    self.i += 1;
                }
                self.i += 1;
                Kind::Atom(String::from_utf8_lossy(&self.s[start..self.i]).into_owned())
            }
            b'[' => {
                self.i += 1;
                let mut v = Vec::new();
                while self.peek() != Some(b']') {
                    v.push(self.value()?);
                    self.comma(b']')?;
                }
                self.i += 1;
                Kind::List(v)
            }
            b'{' => {
                self.i += 1;
                let mut v = Vec::new();
                while self.peek() != Some(b'}') {
                    let k = self.value()?;
                    if self.peek() != Some(b':') {
                        return self.err("expected `:` in a map");
                    }
                    self.i += 1;
                    v.push((k, self.value()?));
                    self.comma(b'}')?;
                }
                self.i += 1;
                Kind::Map(v)
            }
            b'(' => self.parens(None)?,
            _ => {
                let w = self.word();
                if w.is_empty() {
                    return self.err(&format!("unexpected `{}`", c as char));
                }
                let after = self.i;
                if self.peek() == Some(b'(') && !w.starts_with(|c: char| c.is_ascii_digit()) {
                    self.parens(Some(w))?
                } else {
                    self.i = after;
                    Kind::Atom(w)
                }
            }
        };
        Ok(Node {
            start,
            end: self.i,
            kind,
        })
    }
    fn comma(&mut self, close: u8) -> Result<(), String> {
        match self.peek() {
            Some(b',') => {
                self.i += 1;
                Ok(())
            }
            Some(c) if c == close => Ok(()),
            _ => self.err(&format!("expected `,` or `{}`", close as char)),
        }
    }
    /// After `(`: a struct if the first item is `ident :`, else a tuple.
    fn parens(&mut self, name: Option<String>) -> Result<Kind, String> {
        self.i += 1;
        let save = self.i;
        self.skip();
        let w = self.word();
        let is_struct = !w.is_empty() && self.peek() == Some(b':');
        self.i = save;
        if is_struct {
            let mut f = Vec::new();
            while self.peek() != Some(b')') {
                self.skip();
                let k = self.word();
                if self.peek() != Some(b':') {
                    return self.err("expected `field: value`");
                }
                self.i += 1;
                f.push((k, self.value()?));
                self.comma(b')')?;
            }
            self.i += 1;
            Ok(Kind::Struct(name, f))
        } else {
            let mut v = Vec::new();
            while self.peek() != Some(b')') {
                v.push(self.value()?);
                self.comma(b')')?;
            }
            self.i += 1;
            Ok(Kind::Tuple(name, v))
        }
    }
}

/// Parses RON text into its span tree (the first value of the text).
pub fn parse(text: &str) -> Result<Node, String> {
    Parser {
        s: text.as_bytes(),
        i: 0,
    }
    .value()
}

/// Replacements of byte ranges of a text, applied together.
#[derive(Clone, Debug, Default)]
pub struct Edits {
    splices: Vec<(usize, usize, String)>,
}

impl Edits {
    /// Replaces the text of `node` by `text`.
    pub fn replace(&mut self, node: &Node, text: impl Into<String>) {
        self.splices.push((node.start, node.end, text.into()));
    }
    /// Whether something is already added at byte `at` (then the next addition there needs its
    /// own comma).
    fn adds_at(&self, at: usize) -> bool {
        self.splices.iter().any(|s| s.0 == at && s.1 == at)
    }
    /// Adds the field `name: value` at the end of the struct `node`.
    pub fn add_field(&mut self, src: &str, node: &Node, name: &str, value: &str) {
        let close = node.end - 1;
        let before = src[node.start..close].trim_end();
        let text = if (before.ends_with(',') || before.ends_with('(')) && !self.adds_at(close) {
            format!(" {name}: {value}")
        } else {
            format!(", {name}: {value}")
        };
        self.splices.push((close, close, text));
    }
    /// Adds `item` (RON text) after the last item of the list or map `node`.
    pub fn add_item(&mut self, src: &str, node: &Node, item: &str) {
        let close = node.end - 1;
        let before = src[node.start..close].trim_end();
        let text = if (before.ends_with(',') || before.ends_with('[') || before.ends_with('{'))
            && !self.adds_at(close)
        {
            format!(" {item}")
        } else {
            format!(", {item}")
        };
        self.splices.push((close, close, text));
    }
    /// The text with every replacement made; overlapping replacements are refused.
    pub fn apply(mut self, src: &str) -> Result<String, String> {
        self.splices.sort_by_key(|s| (s.0, s.1));
        for w in self.splices.windows(2) {
            if w[1].0 < w[0].1 {
                return Err("two edits of the same value".into());
            }
        }
        let mut out = String::with_capacity(src.len());
        let mut at = 0;
        for (a, b, t) in &self.splices {
            out.push_str(&src[at..*a]);
            out.push_str(t);
            at = *b;
        }
        out.push_str(&src[at..]);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_edits_keeping_comments() {
        let src = "// head\nScenario(\n  name: \"a\", // c\n  dt: 1e-5,\n  shapes: {\"b\": RoundedBox(size: (1.0, 2.0, 3.0), radius: 0.001)},\n  bodies: [Lattice(shape: \"b\", counts: (1, 2, 3), random_orientation_seed: 7), Lattice(shape: \"b\",)],\n)\n";
        let n = parse(src).unwrap();
        assert_eq!(n.name(), Some("Scenario"));
        assert_eq!(n.field("name").unwrap().str(), Some("a"));
        let bodies = n.field("bodies").unwrap().items();
        assert_eq!(bodies.len(), 2);
        let mut e = Edits::default();
        e.replace(bodies[0].field("random_orientation_seed").unwrap(), "9");
        e.add_field(src, &bodies[1], "random_orientation_seed", "9");
        e.replace(n.field("dt").unwrap(), "2e-5");
        let out = e.apply(src).unwrap();
        assert!(out.contains(
            "random_orientation_seed: 9), Lattice(shape: \"b\", random_orientation_seed: 9)"
        ));
        assert!(out.contains("dt: 2e-5,") && out.contains("// c") && out.starts_with("// head"));
        assert!(parse(&out).is_ok());
    }
}
