//! The patch loader's fast path: a serde deserializer that reads the YAML
//! parser's events one at a time and hands them straight to the derived
//! [`crate::model`] structs, with the line and column of every [`crate::Sp`].
//!
//! It sits under [`crate::load_str`] in front of the general loader
//! (serde-saphyr over the same parser), which costs about as much again as
//! the parser itself on a large patch: it buffers every event with its
//! spans and wraps each spanned value in a synthetic map. This path keeps
//! one event of lookahead and nothing else.
//!
//! It only ever *accepts* what it is sure the general loader reads to the
//! same value: block and flow mappings and sequences, and scalars typed as
//! YAML 1.2's core schema types them in the forms a patch uses (decimal
//! numbers, the null spellings, everything else a string). Anything else —
//! an anchor, an alias, a tag, a second document, a number written in hex,
//! an unknown field, a duplicate key, a type error, any syntax error — makes
//! it give up ([`GiveUp`]) and the general loader reads the file from the
//! start, with its own budgets and its own diagnostics. So every diagnostic
//! a user sees comes from one place, and a patch without aliases, which is
//! all this path reads, is bounded by the byte cap alone (no node can come
//! from anything but its own text; the parser bounds the nesting).

use std::borrow::Cow;
use std::fmt;

use granit_parser::{Event, Parser, ScalarStyle, Span, StrInput};
use serde::de::{self, DeserializeOwned, DeserializeSeed, IntoDeserializer, Visitor};

use crate::diagnostic::Loc;

/// The name [`crate::Sp`] asks for: the one serde-saphyr's spanned values
/// use, so that one `Deserialize` serves both loaders.
pub(crate) const SPANNED: &str = "__yaml_spanned";

/// Why the fast path handed the file to the general loader. Never shown to
/// a user; kept for tests and debugging.
#[derive(Debug)]
pub(crate) struct GiveUp(pub String);

impl fmt::Display for GiveUp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for GiveUp {}

impl de::Error for GiveUp {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        GiveUp(msg.to_string())
    }
}

fn give_up<T>(why: impl Into<String>) -> Result<T, GiveUp> {
    Err(GiveUp(why.into()))
}

/// Reads one YAML document as a `T`, or gives up.
pub(crate) fn from_str<T: DeserializeOwned>(text: &str) -> Result<T, GiveUp> {
    let mut de = Events {
        parser: Parser::new_from_str(text),
        peeked: None,
    };
    de.expect_start()?;
    let value = T::deserialize(&mut de)?;
    match de.next()?.0 {
        Event::DocumentEnd { .. } => {}
        _ => return give_up("more than one node at the top"),
    }
    match de.next()?.0 {
        Event::StreamEnd { .. } => Ok(value),
        _ => give_up("more than one document"),
    }
}

/// The parser with one event of lookahead.
struct Events<'a> {
    parser: Parser<'a, StrInput<'a>>,
    peeked: Option<(Event<'a>, Span)>,
}

/// Where a node starts, as serde-saphyr reports it (1-based column).
fn loc(span: &Span) -> Loc {
    Loc {
        line: span.start.line() as u32,
        col: span.start.col() as u32 + 1,
    }
}

/// YAML 1.2 core schema's null, written plain (the empty node included).
fn is_null(value: &str) -> bool {
    matches!(value, "" | "~" | "null" | "Null" | "NULL")
}

/// A plain decimal float in the forms `1`, `-1.5`, `+.5`, `5.`, `1e-3`: the
/// forms on which Rust's parser and YAML's agree. Others (`1_000`, `0x10`,
/// `.inf`, `010`) are left to the general loader.
fn plain_decimal(s: &str) -> bool {
    let b = s.as_bytes();
    let mut i = usize::from(matches!(b.first(), Some(b'+' | b'-')));
    let int = b[i..].iter().take_while(|c| c.is_ascii_digit()).count();
    // `010` is 8 under YAML 1.1's octal, which serde-saphyr can be set to read.
    if int > 1 && b[i] == b'0' {
        return false;
    }
    i += int;
    let mut frac = 0;
    if b.get(i) == Some(&b'.') {
        i += 1;
        frac = b[i..].iter().take_while(|c| c.is_ascii_digit()).count();
        i += frac;
    }
    if int + frac == 0 {
        return false;
    }
    if matches!(b.get(i), Some(b'e' | b'E')) {
        i += 1;
        i += usize::from(matches!(b.get(i), Some(b'+' | b'-')));
        let exp = b[i..].iter().take_while(|c| c.is_ascii_digit()).count();
        if exp == 0 {
            return false;
        }
        i += exp;
    }
    i == b.len()
}

/// A plain unsigned decimal integer: `0`, `7`, `+12`, no leading zeros.
fn plain_unsigned(s: &str) -> Option<u64> {
    let digits = s.strip_prefix('+').unwrap_or(s);
    let ok = !digits.is_empty()
        && digits.bytes().all(|c| c.is_ascii_digit())
        && (digits == "0" || !digits.starts_with('0'));
    if ok {
        digits.parse().ok()
    } else {
        None
    }
}

/// A scalar the fast path can type: no tag, no anchor.
struct Scalar<'a> {
    value: Cow<'a, str>,
    plain: bool,
}

impl<'a> Events<'a> {
    fn next(&mut self) -> Result<(Event<'a>, Span), GiveUp> {
        if let Some(e) = self.peeked.take() {
            return Ok(e);
        }
        match self.parser.next_event() {
            Some(Ok(e)) => Ok(e),
            Some(Err(e)) => give_up(e.to_string()),
            None => give_up("the parser stopped early"),
        }
    }

    fn peek(&mut self) -> Result<&(Event<'a>, Span), GiveUp> {
        if self.peeked.is_none() {
            let e = self.next()?;
            self.peeked = Some(e);
        }
        Ok(self.peeked.as_ref().expect("filled above"))
    }

    fn expect_start(&mut self) -> Result<(), GiveUp> {
        match self.next()?.0 {
            Event::StreamStart { .. } => {}
            _ => return give_up("no stream start"),
        }
        match self.next()?.0 {
            Event::DocumentStart { .. } => Ok(()),
            _ => give_up("no document"),
        }
    }

    /// The next node as a scalar, or give up.
    fn scalar(&mut self) -> Result<Scalar<'a>, GiveUp> {
        match self.next()?.0 {
            Event::Scalar {
                value,
                style,
                anchor_id: 0,
                tag: None,
                ..
            } => Ok(Scalar {
                value,
                plain: matches!(style, ScalarStyle::Plain { .. }),
            }),
            _ => give_up("not a plain scalar"),
        }
    }

    /// Consumes the start of a block or flow collection, or gives up.
    fn start(&mut self, mapping: bool) -> Result<(), GiveUp> {
        match (self.next()?.0, mapping) {
            (
                Event::MappingStart {
                    anchor_id: 0,
                    tag: None,
                    ..
                },
                true,
            )
            | (
                Event::SequenceStart {
                    anchor_id: 0,
                    tag: None,
                    ..
                },
                false,
            ) => Ok(()),
            _ => give_up("not the collection expected"),
        }
    }

    fn unsigned(&mut self) -> Result<u64, GiveUp> {
        let s = self.scalar()?;
        match (s.plain, plain_unsigned(&s.value)) {
            (true, Some(n)) => Ok(n),
            _ => give_up("not a plain unsigned integer"),
        }
    }
}

impl<'de, 'a> de::Deserializer<'de> for &mut Events<'a> {
    type Error = GiveUp;

    /// Nothing in a patch is typed by its text alone; the general loader
    /// reads whatever asks for it.
    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, GiveUp> {
        give_up("a self-describing value")
    }

    fn deserialize_f64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, GiveUp> {
        let s = self.scalar()?;
        if !s.plain || !plain_decimal(&s.value) {
            return give_up("not a plain decimal number");
        }
        // `1e999` overflows: serde-saphyr refuses it for a typed float.
        match s.value.parse::<f64>() {
            Ok(x) if x.is_finite() => v.visit_f64(x),
            _ => give_up("not a finite number"),
        }
    }

    fn deserialize_u32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, GiveUp> {
        match u32::try_from(self.unsigned()?) {
            Ok(n) => v.visit_u32(n),
            Err(_) => give_up("out of range"),
        }
    }

    fn deserialize_u64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, GiveUp> {
        v.visit_u64(self.unsigned()?)
    }

    fn deserialize_str<V: Visitor<'de>>(self, v: V) -> Result<V::Value, GiveUp> {
        self.deserialize_string(v)
    }

    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, GiveUp> {
        let s = self.scalar()?;
        if s.plain && is_null(&s.value) {
            return give_up("null where a string is expected");
        }
        match s.value {
            Cow::Borrowed(b) => v.visit_str(b),
            Cow::Owned(o) => v.visit_string(o),
        }
    }

    fn deserialize_identifier<V: Visitor<'de>>(self, v: V) -> Result<V::Value, GiveUp> {
        self.deserialize_string(v)
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, GiveUp> {
        let null = matches!(
            self.peek()?.0,
            Event::Scalar { ref value, style: ScalarStyle::Plain { .. }, anchor_id: 0, tag: None, .. }
                if is_null(value)
        );
        if null {
            self.next()?;
            v.visit_none()
        } else {
            v.visit_some(self)
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        v: V,
    ) -> Result<V::Value, GiveUp> {
        if name != SPANNED {
            return give_up("a newtype struct");
        }
        let at = loc(&self.peek()?.1);
        v.visit_map(SpannedAccess {
            de: self,
            at,
            stage: 0,
        })
    }

    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, GiveUp> {
        self.start(false)?;
        let mut access = SeqAccess {
            de: self,
            done: false,
        };
        let value = v.visit_seq(&mut access)?;
        if !access.done {
            // A tuple read fewer items than the sequence holds.
            match access.de.next()?.0 {
                Event::SequenceEnd { .. } => {}
                _ => return give_up("a longer sequence than expected"),
            }
        }
        Ok(value)
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, _len: usize, v: V) -> Result<V::Value, GiveUp> {
        self.deserialize_seq(v)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, GiveUp> {
        self.start(true)?;
        let mut access = MapAccess {
            de: self,
            done: false,
        };
        let value = v.visit_map(&mut access)?;
        if !access.done {
            return give_up("a struct visitor stopped early");
        }
        Ok(value)
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, GiveUp> {
        give_up("an ignored value")
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u128 f32 char bytes byte_buf unit unit_struct
        map tuple_struct enum
    }
}

struct SeqAccess<'s, 'a> {
    de: &'s mut Events<'a>,
    done: bool,
}

impl<'de> de::SeqAccess<'de> for &mut SeqAccess<'_, '_> {
    type Error = GiveUp;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, GiveUp> {
        if self.done {
            return Ok(None);
        }
        if matches!(self.de.peek()?.0, Event::SequenceEnd { .. }) {
            self.de.next()?;
            self.done = true;
            return Ok(None);
        }
        seed.deserialize(&mut *self.de).map(Some)
    }
}

struct MapAccess<'s, 'a> {
    de: &'s mut Events<'a>,
    done: bool,
}

impl<'de> de::MapAccess<'de> for &mut MapAccess<'_, '_> {
    type Error = GiveUp;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, GiveUp> {
        if self.done {
            return Ok(None);
        }
        if matches!(self.de.peek()?.0, Event::MappingEnd { .. }) {
            self.de.next()?;
            self.done = true;
            return Ok(None);
        }
        // A key is a scalar that is not null; a merge key `<<` is an
        // unknown field and so gives up too.
        seed.deserialize(&mut *self.de).map(Some)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, GiveUp> {
        seed.deserialize(&mut *self.de)
    }
}

/// A spanned value as [`crate::Sp`] reads it: the entry `loc` (line in the
/// high 32 bits, column in the low), then the entry `value`.
struct SpannedAccess<'s, 'a> {
    de: &'s mut Events<'a>,
    at: Loc,
    stage: u8,
}

impl<'de> de::MapAccess<'de> for SpannedAccess<'_, '_> {
    type Error = GiveUp;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, GiveUp> {
        let key = match self.stage {
            0 => "loc",
            1 => "value",
            _ => return Ok(None),
        };
        seed.deserialize(key.into_deserializer()).map(Some)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, GiveUp> {
        self.stage += 1;
        match self.stage {
            1 => seed.deserialize(pack(self.at).into_deserializer()),
            _ => seed.deserialize(&mut *self.de),
        }
    }
}

pub(crate) fn pack(at: Loc) -> u64 {
    (u64::from(at.line) << 32) | u64::from(at.col)
}

pub(crate) fn unpack(x: u64) -> Loc {
    Loc {
        line: (x >> 32) as u32,
        col: x as u32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_it_reads_and_those_it_leaves() {
        for s in ["1", "-1.5", "+.5", "5.", "1e-3", "1E3", "0.25", "-0", "0"] {
            assert!(plain_decimal(s), "{s}");
        }
        for s in [
            "", "+", ".", "1e", "1_000", "0x10", ".inf", ".nan", "1.2.3", "e3",
        ] {
            assert!(!plain_decimal(s), "{s}");
        }
        assert_eq!(plain_unsigned("7"), Some(7));
        assert_eq!(plain_unsigned("+12"), Some(12));
        assert_eq!(plain_unsigned("0"), Some(0));
        for s in ["01", "-1", "1.0", "", "+", "0o7", "99999999999999999999"] {
            assert_eq!(plain_unsigned(s), None, "{s}");
        }
    }

    #[test]
    fn loc_packs() {
        let at = Loc {
            line: 123_456,
            col: 78,
        };
        assert_eq!(unpack(pack(at)), at);
    }
}
