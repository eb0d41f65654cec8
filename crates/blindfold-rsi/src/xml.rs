//! A minimal, allocation-free tokenizer for the flat, machine-generated XML that RSI exchanges.
//!
//! Why not a general XML parser: the per-cycle path must not allocate, and general parsers keep a
//! stack of open element names on the heap. RSI datagrams are small, flat and attribute-only
//! (`<Rob ...><RIst X="1.0" .../><IPOC>123</IPOC></Rob>`), so this scanner handles exactly that
//! subset: start, end and empty elements; attributes in `"` or `'` quotes; character data;
//! comments, processing instructions and the XML declaration are skipped. Entities are not
//! expanded (an attribute with `&` simply fails to parse as a number). The tests cross-check it
//! against `quick-xml`.

/// One token of the document, borrowing from the datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Token<'a> {
    /// `<name attrs>` or `<name attrs/>`.
    Start {
        /// Element name.
        name: &'a [u8],
        /// The raw attribute text between the name and `>` (iterate with [`Attributes`]).
        attrs: &'a [u8],
        /// Whether the tag was `<.../>`.
        empty: bool,
    },
    /// `</name>`.
    End(&'a [u8]),
    /// Character data between tags (whitespace-only text is skipped).
    Text(&'a [u8]),
}

/// Why the tokenizer gave up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum XmlError {
    /// A construct was not closed before the end of the datagram.
    Unterminated,
    /// A tag is malformed (bad name, bad attribute syntax).
    Malformed,
}

/// Iterator over the tokens of a document.
pub(crate) struct Tokenizer<'a> {
    src: &'a [u8],
    pos: usize,
}

fn find(hay: &[u8], from: usize, needle: &[u8]) -> Option<usize> {
    hay.get(from..)?.windows(needle.len()).position(|w| w == needle).map(|p| p + from)
}

fn is_name_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.' | b':')
}

impl<'a> Tokenizer<'a> {
    pub(crate) fn new(src: &'a [u8]) -> Self {
        Tokenizer { src, pos: 0 }
    }

    /// The next token, `Ok(None)` at the end of the input.
    pub(crate) fn next_token(&mut self) -> Result<Option<Token<'a>>, XmlError> {
        loop {
            let src = self.src;
            if self.pos >= src.len() {
                return Ok(None);
            }
            if src[self.pos] != b'<' {
                let end = src[self.pos..].iter().position(|&b| b == b'<').map_or(src.len(), |p| p + self.pos);
                let text = src[self.pos..end].trim_ascii();
                self.pos = end;
                if text.is_empty() {
                    continue;
                }
                return Ok(Some(Token::Text(text)));
            }
            let rest = &src[self.pos..];
            if rest.starts_with(b"<!--") {
                self.pos = find(src, self.pos + 4, b"-->").ok_or(XmlError::Unterminated)? + 3;
                continue;
            }
            if rest.starts_with(b"<?") {
                self.pos = find(src, self.pos + 2, b"?>").ok_or(XmlError::Unterminated)? + 2;
                continue;
            }
            if rest.starts_with(b"<!") {
                // DOCTYPE or CDATA: RSI never sends them; refuse rather than guess.
                return Err(XmlError::Malformed);
            }
            let close = self.tag_end(self.pos + 1)?;
            let inner = &src[self.pos + 1..close];
            self.pos = close + 1;
            if let Some(name) = inner.strip_prefix(b"/") {
                let name = name.trim_ascii_end();
                if name.is_empty() || !name.iter().all(|&b| is_name_byte(b)) {
                    return Err(XmlError::Malformed);
                }
                return Ok(Some(Token::End(name)));
            }
            let (inner, empty) = match inner.strip_suffix(b"/") {
                Some(i) => (i, true),
                None => (inner, false),
            };
            let name_len = inner.iter().position(|&b| !is_name_byte(b)).unwrap_or(inner.len());
            if name_len == 0 {
                return Err(XmlError::Malformed);
            }
            let attrs = &inner[name_len..];
            if !attrs.is_empty() && !attrs[0].is_ascii_whitespace() {
                return Err(XmlError::Malformed);
            }
            // Validate attribute syntax now so consumers can iterate without error handling.
            let mut it = Attributes::new(attrs);
            while let Some(a) = it.next_attr() {
                a?;
            }
            return Ok(Some(Token::Start { name: &inner[..name_len], attrs, empty }));
        }
    }

    /// Index of the `>` closing the tag that starts at `from`, skipping quoted attribute values.
    fn tag_end(&self, from: usize) -> Result<usize, XmlError> {
        let mut quote = None;
        for (i, &b) in self.src.iter().enumerate().skip(from) {
            match (quote, b) {
                (None, b'"' | b'\'') => quote = Some(b),
                (Some(q), _) if b == q => quote = None,
                (None, b'>') => return Ok(i),
                (None, b'<') => return Err(XmlError::Malformed),
                _ => {}
            }
        }
        Err(XmlError::Unterminated)
    }
}

/// One attribute: `(name, raw value)`.
pub(crate) type Attr<'a> = (&'a [u8], &'a [u8]);

/// Iterator over `name="value"` pairs of a start tag.
pub(crate) struct Attributes<'a> {
    src: &'a [u8],
    pos: usize,
}

impl<'a> Attributes<'a> {
    pub(crate) fn new(src: &'a [u8]) -> Self {
        Attributes { src, pos: 0 }
    }

    /// The next `(name, raw value)`.
    pub(crate) fn next_attr(&mut self) -> Option<Result<Attr<'a>, XmlError>> {
        let s = self.src;
        while self.pos < s.len() && s[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if self.pos >= s.len() {
            return None;
        }
        let start = self.pos;
        while self.pos < s.len() && is_name_byte(s[self.pos]) {
            self.pos += 1;
        }
        let name = &s[start..self.pos];
        while self.pos < s.len() && s[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if name.is_empty() || s.get(self.pos) != Some(&b'=') {
            self.pos = s.len();
            return Some(Err(XmlError::Malformed));
        }
        self.pos += 1;
        while self.pos < s.len() && s[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        let q = match s.get(self.pos) {
            Some(&q @ (b'"' | b'\'')) => q,
            _ => {
                self.pos = s.len();
                return Some(Err(XmlError::Malformed));
            }
        };
        let vstart = self.pos + 1;
        match s[vstart..].iter().position(|&b| b == q) {
            Some(len) => {
                self.pos = vstart + len + 1;
                Some(Ok((name, &s[vstart..vstart + len])))
            }
            None => {
                self.pos = s.len();
                Some(Err(XmlError::Unterminated))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tokens(s: &str) -> Result<Vec<String>, XmlError> {
        let mut t = Tokenizer::new(s.as_bytes());
        let mut out = Vec::new();
        while let Some(tok) = t.next_token()? {
            out.push(match tok {
                Token::Start { name, empty, .. } => {
                    format!("<{}{}>", String::from_utf8_lossy(name), if empty { "/" } else { "" })
                }
                Token::End(n) => format!("</{}>", String::from_utf8_lossy(n)),
                Token::Text(t) => format!("'{}'", String::from_utf8_lossy(t)),
            });
        }
        Ok(out)
    }

    #[test]
    fn tokenizes_flat_document_with_declaration_and_comment() {
        let t = tokens("<?xml version=\"1.0\"?>\n<Rob A='1'><!-- c --><E X=\"a>b\"/> <I>12</I></Rob>").unwrap();
        assert_eq!(t, ["<Rob>", "<E/>", "<I>", "'12'", "</I>", "</Rob>"]);
    }

    #[test]
    fn attributes_in_both_quotes() {
        let mut a = Attributes::new(b" X=\"1.5\" Y = '2'");
        assert_eq!(a.next_attr(), Some(Ok((&b"X"[..], &b"1.5"[..]))));
        assert_eq!(a.next_attr(), Some(Ok((&b"Y"[..], &b"2"[..]))));
        assert_eq!(a.next_attr(), None);
    }

    #[test]
    fn rejects_broken_tags() {
        assert_eq!(tokens("<Rob X=\"1/>"), Err(XmlError::Unterminated));
        assert_eq!(tokens("<Rob X=1/>"), Err(XmlError::Malformed));
        assert_eq!(tokens("<Rob><!DOCTYPE x></Rob>"), Err(XmlError::Malformed));
        assert_eq!(tokens("<Rob"), Err(XmlError::Unterminated));
        assert_eq!(tokens("< Rob>"), Err(XmlError::Malformed));
        assert_eq!(tokens("<a<b>"), Err(XmlError::Malformed));
        assert_eq!(tokens("<!-- x"), Err(XmlError::Unterminated));
    }
}
