//! OpenFOAM's file format as the mesh reader needs it: the `FoamFile` header, ASCII and
//! binary lists of labels, scalars and vectors, `faceList`/`faceCompactList` and `boundary`.
//! Split from the mesh module so that geometry and parsing each read on their own; only
//! `mesh` uses it.

use super::{Note, RawPatch};
use anyhow::{anyhow, bail, Context, Result};
use memmap2::Mmap;
use nalgebra::Vector3;
use std::fs::File;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Ascii,
    Binary,
}

/// The `FoamFile` dictionary of a file.
#[derive(Debug, Clone)]
struct Header {
    format: Format,
    class: String,
    label_bytes: usize,
    scalar_bytes: usize,
    note: Option<String>,
}

/// Maps a file into memory, with errors naming it (missing, compressed, empty).
fn map_file(path: &Path) -> Result<Mmap> {
    let file = File::open(path).map_err(|e| {
        let gz = PathBuf::from(format!("{}.gz", path.display()));
        if gz.exists() {
            anyhow!(
                "{}: missing file; {} exists but compressed meshes are not supported: run \
                 `foamFormatConvert` with `writeCompression off;`",
                path.display(),
                gz.display()
            )
        } else {
            anyhow!("{}: missing file ({e})", path.display())
        }
    })?;
    let len = file
        .metadata()
        .with_context(|| format!("{}: cannot stat", path.display()))?
        .len();
    if len == 0 {
        bail!(
            "{}: empty file: expected an OpenFOAM header and a list",
            path.display()
        );
    }
    // SAFETY: the mesh files are not modified while being read (OpenFOAM writes them before).
    unsafe { Mmap::map(&file) }
        .with_context(|| format!("{}: cannot map into memory", path.display()))
}

/// A cursor over one mapped OpenFOAM file.
pub(super) struct Reader<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    pos: usize,
    header: Header,
}

#[inline]
fn is_delim(b: u8) -> bool {
    b.is_ascii_whitespace() || matches!(b, b'(' | b')' | b'{' | b'}' | b';' | b'"')
}

impl<'a> Reader<'a> {
    /// Opens the cursor and reads the header; `classes` are the accepted `class` values.
    fn new(path: &'a Path, bytes: &'a [u8], classes: &[&str]) -> Result<Reader<'a>> {
        let mut r = Reader {
            path,
            bytes,
            pos: 0,
            header: Header {
                format: Format::Ascii,
                class: String::new(),
                label_bytes: 4,
                scalar_bytes: 8,
                note: None,
            },
        };
        r.read_header()?;
        if !classes.contains(&r.header.class.as_str()) {
            bail!(
                "{}: header entry class is `{}`: expected {}",
                path.display(),
                r.header.class,
                classes.join(" or ")
            );
        }
        Ok(r)
    }

    /// Line number of the cursor (computed only for error messages).
    fn line(&self) -> usize {
        1 + self.bytes[..self.pos.min(self.bytes.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
    }

    /// Error at the cursor: file, line, and what was expected.
    fn err(&self, what: &str) -> anyhow::Error {
        let found = if self.pos >= self.bytes.len() {
            "the end of the file".to_string()
        } else {
            let end = (self.pos + 16).min(self.bytes.len());
            format!(
                "`{}`",
                String::from_utf8_lossy(&self.bytes[self.pos..end]).replace('\n', " ")
            )
        };
        anyhow!(
            "{}: line {}: {}; found {}",
            self.path.display(),
            self.line(),
            what,
            found
        )
    }

    /// Skips white space and C/C++ comments.
    fn skip_space(&mut self) {
        let b = self.bytes;
        loop {
            while self.pos < b.len() && b[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if self.pos + 1 < b.len() && b[self.pos] == b'/' {
                if b[self.pos + 1] == b'/' {
                    while self.pos < b.len() && b[self.pos] != b'\n' {
                        self.pos += 1;
                    }
                    continue;
                } else if b[self.pos + 1] == b'*' {
                    match b[self.pos + 2..].windows(2).position(|w| w == b"*/") {
                        Some(k) => self.pos += 2 + k + 2,
                        None => self.pos = b.len(),
                    }
                    continue;
                }
            }
            break;
        }
    }

    /// The next byte after white space and comments.
    fn peek(&mut self) -> Option<u8> {
        self.skip_space();
        self.bytes.get(self.pos).copied()
    }

    /// Consumes `c` (after white space), or fails naming `ctx`.
    fn expect(&mut self, c: u8, ctx: &str) -> Result<()> {
        if self.peek() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.err(&format!("{ctx}: expected `{}`", c as char)))
        }
    }

    /// A word (run of non-delimiter bytes) or a quoted string without its quotes.
    fn token(&mut self, ctx: &str) -> Result<&'a str> {
        self.skip_space();
        let b = self.bytes;
        let start;
        let end;
        if b.get(self.pos) == Some(&b'"') {
            start = self.pos + 1;
            let k = b[start..]
                .iter()
                .position(|&c| c == b'"')
                .ok_or_else(|| self.err(&format!("{ctx}: unterminated string")))?;
            end = start + k;
            self.pos = end + 1;
        } else {
            start = self.pos;
            while self.pos < b.len() && !is_delim(b[self.pos]) {
                self.pos += 1;
            }
            end = self.pos;
            if end == start {
                return Err(self.err(&format!("{ctx}: expected a word")));
            }
        }
        std::str::from_utf8(&b[start..end])
            .map_err(|_| self.err(&format!("{ctx}: expected ASCII text")))
    }

    /// Reads `FoamFile { format ..; class ..; arch ..; note ..; ... }`.
    fn read_header(&mut self) -> Result<()> {
        let w = self
            .token("header")
            .map_err(|_| self.err("expected the OpenFOAM header `FoamFile {`"))?;
        if w != "FoamFile" {
            bail!(
                "{}: expected the OpenFOAM header `FoamFile {{`, found `{}`",
                self.path.display(),
                w
            );
        }
        self.expect(b'{', "header FoamFile")?;
        let mut format = None;
        loop {
            if self.peek() == Some(b'}') {
                self.pos += 1;
                break;
            }
            let key = self.token("header entry")?;
            let mut value = String::new();
            loop {
                match self.peek() {
                    Some(b';') => {
                        self.pos += 1;
                        break;
                    }
                    None | Some(b'}') => {
                        return Err(self.err(&format!("header entry {key}: expected `;`")))
                    }
                    _ => {
                        let t = self.token(&format!("header entry {key}"))?;
                        if !value.is_empty() {
                            value.push(' ');
                        }
                        value.push_str(t);
                    }
                }
            }
            match key {
                "format" => {
                    format = Some(match value.as_str() {
                        "ascii" => Format::Ascii,
                        "binary" => Format::Binary,
                        v => bail!(
                            "{}: header entry format is `{v}`: expected ascii or binary",
                            self.path.display()
                        ),
                    })
                }
                "class" => self.header.class = value,
                "note" => self.header.note = Some(value),
                "arch" => self.parse_arch(&value)?,
                _ => {}
            }
        }
        self.header.format = format.ok_or_else(|| {
            anyhow!(
                "{}: header has no entry format: expected ascii or binary",
                self.path.display()
            )
        })?;
        Ok(())
    }

    /// Reads `arch "LSB;label=32;scalar=64"`.
    fn parse_arch(&mut self, arch: &str) -> Result<()> {
        for item in arch.split(';').map(str::trim) {
            match item.split_once('=') {
                Some(("label", "32")) => self.header.label_bytes = 4,
                Some(("label", "64")) => self.header.label_bytes = 8,
                Some(("scalar", "32")) => self.header.scalar_bytes = 4,
                Some(("scalar", "64")) => self.header.scalar_bytes = 8,
                Some((k @ ("label" | "scalar"), v)) => {
                    bail!(
                        "{}: header entry arch: {k}={v}: expected {k}=32 or {k}=64",
                        self.path.display()
                    )
                }
                None if item == "MSB" => {
                    bail!(
                        "{}: header entry arch is big-endian (MSB): expected LSB",
                        self.path.display()
                    )
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// An ASCII integer.
    fn ascii_label(&mut self, ctx: &str) -> Result<i64> {
        self.skip_space();
        let b = self.bytes;
        let start = self.pos;
        let neg = b.get(self.pos) == Some(&b'-');
        if neg {
            self.pos += 1;
        }
        let mut v: i64 = 0;
        let d0 = self.pos;
        while self.pos < b.len() && b[self.pos].is_ascii_digit() {
            v = v.wrapping_mul(10).wrapping_add((b[self.pos] - b'0') as i64);
            self.pos += 1;
        }
        if self.pos == d0 || self.pos - d0 > 18 || (self.pos < b.len() && !is_delim(b[self.pos])) {
            self.pos = start;
            return Err(self.err(&format!("{ctx}: expected an integer")));
        }
        Ok(if neg { -v } else { v })
    }

    /// An ASCII floating-point number.
    fn ascii_scalar(&mut self, ctx: &str) -> Result<f64> {
        self.skip_space();
        let b = self.bytes;
        let start = self.pos;
        while self.pos < b.len() && !is_delim(b[self.pos]) {
            self.pos += 1;
        }
        // ASCII digits only here, so the bytes are valid UTF-8 whenever parse succeeds
        let s = std::str::from_utf8(&b[start..self.pos]).ok();
        match s.and_then(|s| s.parse::<f64>().ok()) {
            Some(v) => Ok(v),
            None => {
                self.pos = start;
                Err(self.err(&format!("{ctx}: expected a number")))
            }
        }
    }

    /// A list size: a non-negative integer.
    fn list_size(&mut self, ctx: &str) -> Result<usize> {
        let n = self.ascii_label(&format!("{ctx}: list size"))?;
        usize::try_from(n).map_err(|_| {
            self.err(&format!(
                "{ctx}: list size {n}: expected a non-negative integer"
            ))
        })
    }

    /// `n` raw bytes of a binary list, bounds-checked.
    fn raw(&mut self, n_items: usize, item_bytes: usize, ctx: &str) -> Result<&'a [u8]> {
        let len = n_items * item_bytes;
        if self.pos + len > self.bytes.len() {
            bail!(
                "{}: {ctx}: truncated list: expected {n_items} items of {item_bytes} bytes from byte {} but the \
                 file has {} bytes",
                self.path.display(),
                self.pos,
                self.bytes.len()
            );
        }
        let s = &self.bytes[self.pos..self.pos + len];
        self.pos += len;
        Ok(s)
    }

    /// Converts a label to u32, naming the entry and index when negative or too large.
    fn to_u32(&self, v: i64, ctx: &str, i: usize) -> Result<u32> {
        if (0..u32::MAX as i64).contains(&v) {
            Ok(v as u32)
        } else {
            bail!(
                "{}: {ctx}: entry {i} is {v}: expected a label in 0..2^32-1",
                self.path.display()
            )
        }
    }

    /// A list of labels, `N(...)` or `N{v}`, ASCII or binary per the header.
    fn label_list(&mut self, ctx: &str, out: &mut Vec<u32>) -> Result<usize> {
        let n = self.list_size(ctx)?;
        out.reserve(n);
        match self.peek() {
            Some(b'{') => {
                self.pos += 1;
                let v = if self.header.format == Format::Binary {
                    let raw = self.raw(1, self.header.label_bytes, ctx)?;
                    decode_label(raw, self.header.label_bytes)
                } else {
                    self.ascii_label(ctx)?
                };
                let v = self.to_u32(v, ctx, 0)?;
                out.extend(std::iter::repeat_n(v, n));
                self.expect(b'}', ctx)?;
                return Ok(n);
            }
            Some(b'(') => self.pos += 1,
            _ => return Err(self.err(&format!("{ctx}: expected `(` after the list size {n}"))),
        }
        if self.header.format == Format::Binary {
            let lb = self.header.label_bytes;
            let raw = self.raw(n, lb, ctx)?;
            for (i, chunk) in raw.chunks_exact(lb).enumerate() {
                out.push(self.to_u32(decode_label(chunk, lb), ctx, i)?);
            }
        } else {
            for i in 0..n {
                let v = self
                    .ascii_label(ctx)
                    .map_err(|e| e.context(format!("{ctx}: item {i} of {n}")))?;
                out.push(self.to_u32(v, ctx, i)?);
            }
        }
        self.expect(b')', &format!("{ctx}: end of a list of {n}"))?;
        Ok(n)
    }
}

/// A little-endian label of 4 or 8 bytes.
#[inline]
fn decode_label(b: &[u8], size: usize) -> i64 {
    if size == 4 {
        i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as i64
    } else {
        i64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
    }
}

/// A little-endian scalar of 4 or 8 bytes.
#[inline]
fn decode_scalar(b: &[u8], size: usize) -> f64 {
    if size == 8 {
        f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
    } else {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64
    }
}

/// Reads `points` (vectorField).
pub(super) fn read_points(path: &Path) -> Result<Vec<Vector3<f64>>> {
    let map = map_file(path)?;
    let mut r = Reader::new(path, &map, &["vectorField"])?;
    let ctx = "points";
    let n = r.list_size(ctx)?;
    r.expect(b'(', &format!("{ctx}: after the list size {n}"))?;
    let mut pts = Vec::with_capacity(n);
    if r.header.format == Format::Binary {
        let sb = r.header.scalar_bytes;
        let raw = r.raw(3 * n, sb, ctx)?;
        for c in raw.chunks_exact(3 * sb) {
            pts.push(Vector3::new(
                decode_scalar(&c[..sb], sb),
                decode_scalar(&c[sb..2 * sb], sb),
                decode_scalar(&c[2 * sb..], sb),
            ));
        }
    } else {
        for i in 0..n {
            let ictx = format!("points: point {i} of {n}");
            r.expect(b'(', &ictx)?;
            let x = r.ascii_scalar(&ictx)?;
            let y = r.ascii_scalar(&ictx)?;
            let z = r.ascii_scalar(&ictx)?;
            r.expect(b')', &ictx)?;
            pts.push(Vector3::new(x, y, z));
        }
    }
    r.expect(b')', &format!("{ctx}: end of a list of {n}"))?;
    Ok(pts)
}

/// Reads `faces` (faceList or faceCompactList), as CSR offsets and point labels.
pub(super) fn read_faces(path: &Path) -> Result<(Vec<usize>, Vec<u32>)> {
    let map = map_file(path)?;
    let mut r = Reader::new(path, &map, &["faceList", "faceCompactList"])?;
    let mut offsets = Vec::new();
    let mut labels = Vec::new();
    if r.header.class == "faceCompactList" {
        // offsets (n_faces + 1) then the concatenated point labels
        let mut off = Vec::new();
        r.label_list("faces: offsets", &mut off)?;
        r.label_list("faces: point labels", &mut labels)?;
        if off.is_empty() {
            off.push(0);
        }
        if off[0] != 0
            || off.windows(2).any(|w| w[1] < w[0])
            || *off.last().unwrap_or(&0) as usize != labels.len()
        {
            bail!(
                "{}: faces: the offsets list is not increasing from 0 to the number of point labels ({})",
                path.display(),
                labels.len()
            );
        }
        offsets = off.into_iter().map(|o| o as usize).collect();
    } else {
        let n = r.list_size("faces")?;
        r.expect(b'(', &format!("faces: after the list size {n}"))?;
        offsets.reserve(n + 1);
        offsets.push(0);
        labels.reserve(4 * n);
        for i in 0..n {
            r.label_list(&format!("faces: face {i} of {n}"), &mut labels)?;
            offsets.push(labels.len());
        }
        r.expect(b')', &format!("faces: end of a list of {n}"))?;
    }
    Ok((offsets, labels))
}

/// Reads `owner`, with the sizes in its note.
pub(super) fn read_owner(path: &Path) -> Result<(Vec<u32>, Note)> {
    let map = map_file(path)?;
    let mut r = Reader::new(path, &map, &["labelList"])?;
    let note = r
        .header
        .note
        .as_deref()
        .map(Note::parse)
        .unwrap_or_default();
    let mut v = Vec::new();
    r.label_list("owner", &mut v)?;
    Ok((v, note))
}

/// Reads a labelList file such as `neighbour`.
pub(super) fn read_labels_file(path: &Path, ctx: &str) -> Result<Vec<u32>> {
    let map = map_file(path)?;
    let mut r = Reader::new(path, &map, &["labelList"])?;
    let mut v = Vec::new();
    r.label_list(ctx, &mut v)?;
    Ok(v)
}

/// Reads `boundary` (polyBoundaryMesh): name, type, nFaces, startFace, neighbProcNo per patch.
pub(super) fn read_boundary(path: &Path) -> Result<Vec<RawPatch>> {
    let map = map_file(path)?;
    let mut r = Reader::new(path, &map, &["polyBoundaryMesh"])?;
    let n = r.list_size("boundary")?;
    r.expect(b'(', &format!("boundary: after the list size {n}"))?;
    let mut patches = Vec::with_capacity(n);
    for _ in 0..n {
        let name = r.token("boundary: patch name")?.to_string();
        let ctx = format!("boundary: patch {name}");
        r.expect(b'{', &ctx)?;
        let (mut kind, mut size, mut start, mut nbr) = (None, None, None, None);
        loop {
            if r.peek() == Some(b'}') {
                r.pos += 1;
                break;
            }
            let key = r.token(&ctx)?;
            let mut value = Vec::new();
            let mut depth = 0i32;
            loop {
                match r.peek() {
                    Some(b';') if depth == 0 => {
                        r.pos += 1;
                        break;
                    }
                    Some(c @ (b'(' | b')' | b'{' | b'}' | b';')) => {
                        if c == b'}' && depth == 0 {
                            return Err(r.err(&format!("{ctx}: entry {key}: expected `;`")));
                        }
                        depth += match c {
                            b'(' | b'{' => 1,
                            b')' | b'}' => -1,
                            _ => 0,
                        };
                        r.pos += 1;
                    }
                    None => return Err(r.err(&format!("{ctx}: entry {key}: expected `;`"))),
                    _ => value.push(r.token(&ctx)?),
                }
            }
            let num = |v: &[&str]| -> Result<usize> {
                match v {
                    [s] => s.parse::<usize>().map_err(|_| {
                        anyhow!(
                            "{}: {ctx}: entry {key} is `{s}`: expected a non-negative integer",
                            path.display()
                        )
                    }),
                    _ => bail!(
                        "{}: {ctx}: entry {key} is `{}`: expected one integer",
                        path.display(),
                        v.join(" ")
                    ),
                }
            };
            match key {
                "type" => kind = value.first().map(|s| s.to_string()),
                "nFaces" => size = Some(num(&value)?),
                "startFace" => start = Some(num(&value)?),
                "neighbProcNo" => nbr = Some(num(&value)?),
                _ => {}
            }
        }
        let missing = |k: &str| anyhow!("{}: {ctx}: missing entry {k}", path.display());
        let kind = kind.ok_or_else(|| missing("type"))?;
        let neighbour_rank = if kind == "processor" || kind == "processorCyclic" {
            Some(nbr.ok_or_else(|| missing("neighbProcNo"))?)
        } else {
            None
        };
        patches.push(RawPatch {
            name,
            kind,
            size: size.ok_or_else(|| missing("nFaces"))?,
            start: start.ok_or_else(|| missing("startFace"))?,
            neighbour_rank,
        });
    }
    r.expect(b')', &format!("boundary: end of a list of {n}"))?;
    Ok(patches)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A parse error names the file, the line and what was expected.
    #[test]
    fn truncated_ascii_list_error() {
        let text =
            b"FoamFile { version 2.0; format ascii; class labelList; object owner; }\n3\n(\n0 1\n";
        let path = Path::new("/case/constant/polyMesh/owner");
        let mut r = Reader::new(path, text, &["labelList"]).expect("header");
        let mut v = Vec::new();
        let e = format!("{:#}", r.label_list("owner", &mut v).unwrap_err());
        assert!(
            e.contains("/case/constant/polyMesh/owner") && e.contains("item 2 of 3"),
            "{e}"
        );
        assert!(
            e.contains("expected an integer") && e.contains("end of the file"),
            "{e}"
        );
    }

    /// Binary labels with 64-bit arch, uniform `N{v}` lists and one-line short lists all read.
    #[test]
    fn list_forms() {
        let mut text =
            b"FoamFile { format binary; class labelList; arch \"LSB;label=64;scalar=64\"; }\n2\n("
                .to_vec();
        text.extend_from_slice(&7i64.to_le_bytes());
        text.extend_from_slice(&9i64.to_le_bytes());
        text.extend_from_slice(b")\n");
        let mut r = Reader::new(Path::new("x"), &text, &["labelList"]).expect("header");
        let mut v = Vec::new();
        r.label_list("t", &mut v).expect("binary list");
        assert_eq!(v, vec![7, 9]);
        let text = b"FoamFile { format ascii; class labelList; } 3{4} 2(5 6)";
        let mut r = Reader::new(Path::new("x"), text, &["labelList"]).expect("header");
        let mut v = Vec::new();
        r.label_list("t", &mut v).expect("uniform");
        r.label_list("t", &mut v).expect("short");
        assert_eq!(v, vec![4, 4, 4, 5, 6]);
    }
}
