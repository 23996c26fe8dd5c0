//! Stanford PLY, ASCII and binary (both byte orders): vertex positions, vertex colours,
//! per-vertex UVs (`u v`, `s t`, `texture_u texture_v`), per-corner UVs (`texcoord` lists
//! and Artec's `multi_texture_vertex` / `multi_texture_face`), `comment TextureFile`.

use crate::hash::HashMap;
use std::io::Write;
use std::path::Path;

use crate::io::atomic::write_atomic;
use crate::io::error::{At, IoError};
use crate::io::texture::read_texture;
use crate::mesh::SurfaceMesh;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Ascii,
    LittleEndian,
    BigEndian,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Debug, Clone)]
enum Property {
    Scalar { name: String, ty: Scalar },
    List { name: String, count: Scalar, item: Scalar },
}

impl Property {
    fn name(&self) -> &str {
        match self {
            Property::Scalar { name, .. } | Property::List { name, .. } => name,
        }
    }
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

/// The values of one property of one element: scalars, or lists (flat values + offsets).
#[derive(Debug, Default)]
struct Column {
    values: Vec<f64>,
    /// For lists: `offsets[i]..offsets[i + 1]` are the values of instance `i`.
    offsets: Option<Vec<usize>>,
    is_float: bool,
}

struct Header {
    format: Format,
    elements: Vec<Element>,
    texture_file: Option<String>,
    data_start: usize,
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header, IoError> {
    let bad = |line: usize, msg: String| IoError::malformed(path, At::Line(line), msg);
    if !bytes.starts_with(b"ply") {
        return Err(IoError::malformed(path, At::Byte(0), "not a PLY file: it does not start with 'ply'"));
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut texture_file = None;
    let mut pos = 0usize;
    let mut line_no = 0usize;
    loop {
        let Some(nl) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err(bad(line_no + 1, "header ends without 'end_header'".into()));
        };
        let line = String::from_utf8_lossy(&bytes[pos..pos + nl]).trim().to_string();
        pos += nl + 1;
        line_no += 1;
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        match words.as_slice() {
            ["ply"] if line_no == 1 => {}
            ["format", f, _version] => {
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::LittleEndian,
                    "binary_big_endian" => Format::BigEndian,
                    other => return Err(bad(line_no, format!("unknown format '{other}' (expected ascii, binary_little_endian or binary_big_endian)"))),
                })
            }
            ["comment", "TextureFile", name, ..] => texture_file = Some(name.to_string()),
            ["comment", ..] | ["obj_info", ..] => {}
            ["element", name, count] => {
                let count = count.parse().map_err(|_| bad(line_no, format!("element count '{count}' is not a whole number")))?;
                elements.push(Element { name: name.to_string(), count, properties: Vec::new() });
            }
            ["property", "list", count, item, name] => {
                let el = elements.last_mut().ok_or_else(|| bad(line_no, "property before any element".into()))?;
                let count_ty = Scalar::parse(count).ok_or_else(|| bad(line_no, format!("unknown property type '{count}'")))?;
                let item_ty = Scalar::parse(item).ok_or_else(|| bad(line_no, format!("unknown property type '{item}'")))?;
                if count_ty.is_float() {
                    return Err(bad(line_no, format!("list count type '{count}' must be an integer type")));
                }
                el.properties.push(Property::List { name: name.to_string(), count: count_ty, item: item_ty });
            }
            ["property", ty, name] => {
                let el = elements.last_mut().ok_or_else(|| bad(line_no, "property before any element".into()))?;
                let ty = Scalar::parse(ty)
                    .ok_or_else(|| bad(line_no, format!("unknown property type '{ty}' (expected char, uchar, short, ushort, int, uint, float, double)")))?;
                el.properties.push(Property::Scalar { name: name.to_string(), ty });
            }
            ["end_header"] => break,
            [] => {}
            _ => return Err(bad(line_no, format!("unexpected header line '{line}'"))),
        }
    }
    let format = format.ok_or_else(|| IoError::malformed(path, At::Whole, "header has no 'format' line"))?;
    Ok(Header { format, elements, texture_file, data_start: pos })
}

/// Reads values one at a time from the body, ASCII or binary, and knows where it is.
struct Body<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    pos: usize,
    format: Format,
    line: usize,
}

impl Body<'_> {
    // `what` names the value for an error only: made only then (one string per value made
    // the reading of a 1M-triangle binary scan take four times as long).
    fn read(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<f64, IoError> {
        match self.format {
            Format::Ascii => self.read_ascii(what),
            _ => self.read_binary(ty, what),
        }
    }

    fn read_ascii(&mut self, what: &dyn Fn() -> String) -> Result<f64, IoError> {
        while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
            if self.bytes[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < self.bytes.len() && !self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(IoError::malformed(self.path, At::Line(self.line), format!("file ends while reading {}", what())));
        }
        let word = std::str::from_utf8(&self.bytes[start..self.pos]).unwrap_or("?");
        word.parse::<f64>()
            .map_err(|_| IoError::malformed(self.path, At::Line(self.line), format!("expected a number for {}, found '{}'", what(), word.escape_debug())))
    }

    fn read_binary(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<f64, IoError> {
        let n = ty.size();
        if self.pos + n > self.bytes.len() {
            return Err(IoError::malformed(
                self.path,
                At::Byte(self.pos as u64),
                format!("file ends while reading {} (truncated: {} bytes in all)", what(), self.bytes.len()),
            ));
        }
        let x = decode(ty, &self.bytes[self.pos..], self.format == Format::BigEndian);
        self.pos += n;
        Ok(x)
    }

    fn at(&self) -> At {
        match self.format {
            Format::Ascii => At::Line(self.line),
            _ => At::Byte(self.pos as u64),
        }
    }
}

/// The scalar of type `ty` at the start of `b` (which holds at least its bytes).
#[inline]
fn decode(ty: Scalar, b: &[u8], big_endian: bool) -> f64 {
    macro_rules! num {
        ($t:ty, $n:expr) => {{
            let a: [u8; $n] = b[..$n].try_into().expect("the caller checked the length");
            (if big_endian { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }) as f64
        }};
    }
    match ty {
        Scalar::I8 => b[0] as i8 as f64,
        Scalar::U8 => b[0] as f64,
        Scalar::I16 => num!(i16, 2),
        Scalar::U16 => num!(u16, 2),
        Scalar::I32 => num!(i32, 4),
        Scalar::U32 => num!(u32, 4),
        Scalar::F32 => num!(f32, 4),
        Scalar::F64 => num!(f64, 8),
    }
}

/// An element of scalars only in a binary body (a scanner's vertices): every instance the
/// same bytes, read in one pass with the length checked once.
fn read_fixed(body: &mut Body, el: &Element, cols: &mut [Column]) -> Result<(), IoError> {
    let layout: Vec<(usize, Scalar)> = el
        .properties
        .iter()
        .scan(0, |offset, p| match p {
            Property::Scalar { ty, .. } => {
                let at = *offset;
                *offset += ty.size();
                Some((at, *ty))
            }
            Property::List { .. } => unreachable!("only elements of scalars"),
        })
        .collect();
    let stride: usize = layout.iter().map(|(_, ty)| ty.size()).sum();
    let need = el.count * stride;
    if body.pos + need > body.bytes.len() {
        let whole = (body.bytes.len() - body.pos) / stride.max(1);
        return Err(IoError::malformed(
            body.path,
            At::Byte((body.pos + whole * stride) as u64),
            format!("file ends while reading {} {whole} (truncated: {} bytes in all)", el.name, body.bytes.len()),
        ));
    }
    let big = body.format == Format::BigEndian;
    for chunk in body.bytes[body.pos..body.pos + need].chunks_exact(stride.max(1)) {
        for (col, &(at, ty)) in cols.iter_mut().zip(&layout) {
            col.values.push(decode(ty, &chunk[at..], big));
        }
    }
    body.pos += need;
    Ok(())
}

/// An element of one list only in a binary body (a scanner's faces): each instance's count
/// and items decoded directly.
fn read_one_list(body: &mut Body, el: &Element, col: &mut Column) -> Result<(), IoError> {
    let Some(Property::List { name, count, item }) = el.properties.first() else { unreachable!("only elements of one list") };
    let big = body.format == Format::BigEndian;
    let (cs, is) = (count.size(), item.size());
    let offsets = col.offsets.as_mut().expect("list column");
    let ends = |body: &Body, i: usize| {
        IoError::malformed(
            body.path,
            At::Byte(body.pos as u64),
            format!("file ends while reading property '{name}' of {} {i} (truncated: {} bytes in all)", el.name, body.bytes.len()),
        )
    };
    for i in 0..el.count {
        if body.pos + cs > body.bytes.len() {
            return Err(ends(body, i));
        }
        let n = decode(*count, &body.bytes[body.pos..], big);
        if !(0.0..=1_000_000.0).contains(&n) || n.fract() != 0.0 {
            return Err(IoError::malformed(body.path, At::Byte(body.pos as u64), format!("list length {n} of property '{name}' of {} {i} is not valid", el.name)));
        }
        body.pos += cs;
        let n = n as usize;
        if body.pos + n * is > body.bytes.len() {
            return Err(ends(body, i));
        }
        for k in 0..n {
            col.values.push(decode(*item, &body.bytes[body.pos + k * is..], big));
        }
        body.pos += n * is;
        offsets.push(col.values.len());
    }
    Ok(())
}

type Columns = HashMap<String, HashMap<String, Column>>;

fn read_body(path: &Path, bytes: &[u8], header: &Header) -> Result<Columns, IoError> {
    let header_lines = bytes[..header.data_start].iter().filter(|&&b| b == b'\n').count();
    let mut body = Body { path, bytes, pos: header.data_start, format: header.format, line: header_lines + 1 };
    let mut all = Columns::default();
    // What the header promises must fit in what the file holds, before anything is made
    // for it: each element takes at least its scalars' and list counts' bytes (binary) or
    // a character a value (ASCII).
    let body_bytes = (bytes.len() - header.data_start) as f64;
    let least: f64 = header
        .elements
        .iter()
        .map(|el| {
            let each: usize = el
                .properties
                .iter()
                .map(|p| match (header.format, p) {
                    (Format::Ascii, _) => 1,
                    (_, Property::Scalar { ty, .. }) => ty.size(),
                    (_, Property::List { count, .. }) => count.size(),
                })
                .sum();
            el.count as f64 * each as f64
        })
        .sum();
    if least > body_bytes {
        let counts: Vec<String> = header.elements.iter().map(|e| format!("{} of element '{}'", e.count, e.name)).collect();
        return Err(IoError::malformed(
            path,
            At::Whole,
            format!("the header promises {}, which needs at least {least:.0} bytes, but the file holds {body_bytes:.0} after its header (truncated, or a wrong count)", counts.join(" and ")),
        ));
    }
    for el in &header.elements {
        let mut cols: Vec<Column> = el
            .properties
            .iter()
            .map(|p| match p {
                Property::Scalar { ty, .. } => Column { values: Vec::with_capacity(el.count), offsets: None, is_float: ty.is_float() },
                Property::List { item, .. } => Column { values: Vec::with_capacity(3 * el.count), offsets: Some(vec![0]), is_float: item.is_float() },
            })
            .collect();
        let scalars_only = el.properties.iter().all(|p| matches!(p, Property::Scalar { .. }));
        let one_list = matches!(el.properties[..], [Property::List { .. }]);
        if header.format != Format::Ascii && (scalars_only && !el.properties.is_empty() || one_list) {
            if one_list {
                read_one_list(&mut body, el, &mut cols[0])?;
            } else {
                read_fixed(&mut body, el, &mut cols)?;
            }
            let named = el.properties.iter().map(|p| p.name().to_string()).zip(cols).collect();
            all.insert(el.name.clone(), named);
            continue;
        }
        for i in 0..el.count {
            for (p, col) in el.properties.iter().zip(cols.iter_mut()) {
                let what = || format!("property '{}' of {} {i}", p.name(), el.name);
                match p {
                    Property::Scalar { ty, .. } => col.values.push(body.read(*ty, &what)?),
                    Property::List { count, item, .. } => {
                        let at = body.at();
                        let n = body.read(*count, &what)?;
                        if !(0.0..=1_000_000.0).contains(&n) || n.fract() != 0.0 {
                            return Err(IoError::malformed(path, at, format!("list length {n} of {} is not valid", what())));
                        }
                        for _ in 0..n as usize {
                            col.values.push(body.read(*item, &what)?);
                        }
                        col.offsets.as_mut().expect("list column").push(col.values.len());
                    }
                }
            }
        }
        let named = el.properties.iter().map(|p| p.name().to_string()).zip(cols).collect();
        all.insert(el.name.clone(), named);
    }
    Ok(all)
}

/// Reads a PLY file to a [`SurfaceMesh`]. `texture` overrides a `comment TextureFile`.
pub fn read_ply(path: &Path, texture: Option<&Path>) -> Result<SurfaceMesh, IoError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::Open { path: path.into(), source })?;
    let header = parse_header(path, &bytes)?;
    let cols = read_body(path, &bytes, &header)?;
    let whole = |msg: String| IoError::malformed(path, At::Whole, msg);

    let vertex = cols.get("vertex").ok_or_else(|| whole("no 'vertex' element".into()))?;
    let face = cols.get("face").ok_or_else(|| whole("no 'face' element".into()))?;
    check_scalars(path, &cols)?;
    let coord = |name: &str| vertex.get(name).ok_or_else(|| whole(format!("vertex element has no '{name}' property")));
    let (x, y, z) = (coord("x")?, coord("y")?, coord("z")?);
    let nv = x.values.len();
    let mut v = Vec::with_capacity(nv);
    for i in 0..nv {
        let p = [x.values[i], y.values[i], z.values[i]];
        if p.iter().any(|c| !c.is_finite()) {
            return Err(whole(format!("vertex {i} has a coordinate that is not finite: {p:?}")));
        }
        v.push(p);
    }

    let indices = face.get("vertex_indices").or_else(|| face.get("vertex_index")).ok_or_else(|| whole("face element has no 'vertex_indices' list".into()))?;
    let offsets = indices.offsets.as_ref().ok_or_else(|| whole("'vertex_indices' is not a list".into()))?;
    // Each polygon is fan-triangulated; `corner_of` maps triangle corners back to polygon
    // corners, for per-corner UVs (only kept when the file has them).
    let corners_wanted = face.contains_key("texcoord") || cols.contains_key("multi_texture_face");
    let mut f = Vec::with_capacity(offsets.len().saturating_sub(1));
    let mut corner_of: Vec<(usize, [usize; 3])> = Vec::new();
    for (fi, w) in offsets.windows(2).enumerate() {
        let poly = &indices.values[w[0]..w[1]];
        if poly.len() < 3 {
            return Err(whole(format!("face {fi} has {} corners (at least 3 expected)", poly.len())));
        }
        for &i in poly {
            if !(i >= 0.0 && i.fract() == 0.0 && (i as usize) < nv) {
                return Err(whole(format!("face {fi} refers to vertex {i}, but there are {nv} vertices (numbered from 0)")));
            }
        }
        for k in 1..poly.len() - 1 {
            f.push([poly[0] as u32, poly[k] as u32, poly[k + 1] as u32]);
            if corners_wanted {
                corner_of.push((fi, [w[0], w[0] + k, w[0] + k + 1]));
            }
        }
    }
    let mut mesh = SurfaceMesh::new(v, f);
    mesh.colour = vertex_colour(vertex);
    mesh.uv = corner_uv(path, &cols, vertex, face, &mesh.f, &corner_of, offsets)?;

    let texture_path = texture.map(Path::to_path_buf).or_else(|| header.texture_file.as_ref().map(|t| path.parent().unwrap_or(Path::new(".")).join(t)));
    if let Some(tp) = texture_path {
        if mesh.uv.is_some() && (texture.is_some() || tp.exists()) {
            mesh.texture = Some(read_texture(&tp)?);
        } else if mesh.uv.is_some() {
            log::warn!("{}: texture file {} named in the header does not exist", path.display(), tp.display());
        }
    }
    Ok(mesh)
}

/// The properties read as one number per element (coordinates, colours, UVs) must be
/// declared as scalars, and the index lists as lists: a list where a number belongs would
/// be read out of step with its element.
fn check_scalars(path: &Path, cols: &Columns) -> Result<(), IoError> {
    const SCALARS: [(&str, &[&str]); 2] = [
        (
            "vertex",
            &[
                "x",
                "y",
                "z",
                "red",
                "green",
                "blue",
                "r",
                "g",
                "b",
                "diffuse_red",
                "diffuse_green",
                "diffuse_blue",
                "u",
                "v",
                "s",
                "t",
                "texture_u",
                "texture_v",
            ],
        ),
        ("multi_texture_vertex", &["u", "v"]),
    ];
    const LISTS: [(&str, &[&str]); 2] = [("face", &["vertex_indices", "vertex_index", "texcoord"]), ("multi_texture_face", &["texture_vertex_indices"])];
    let wrong = |(element, names): (&str, &[&str]), list: bool| {
        names.iter().find(|name| cols.get(element).and_then(|e| e.get(**name)).is_some_and(|c| c.offsets.is_some() != list)).map(|name| {
            let (is, must) = if list { ("a single number", "a list") } else { ("a list", "a single number") };
            IoError::malformed(path, At::Whole, format!("property '{name}' of element '{element}' is declared as {is}; it must be {must}"))
        })
    };
    if let Some(e) = SCALARS.into_iter().find_map(|x| wrong(x, false)).or_else(|| LISTS.into_iter().find_map(|x| wrong(x, true))) {
        return Err(e);
    }
    Ok(())
}

fn vertex_colour(vertex: &HashMap<String, Column>) -> Option<Vec<[u8; 3]>> {
    let names = [["red", "green", "blue"], ["r", "g", "b"], ["diffuse_red", "diffuse_green", "diffuse_blue"]];
    names.iter().find_map(|n| {
        let c: Vec<&Column> = n.iter().map(|k| vertex.get(*k)).collect::<Option<_>>()?;
        let scale = if c[0].is_float { 255.0 } else { 1.0 };
        Some((0..c[0].values.len()).map(|i| std::array::from_fn(|k| (c[k].values[i] * scale).round().clamp(0.0, 255.0) as u8)).collect())
    })
}

fn corner_uv(
    path: &Path,
    cols: &Columns,
    vertex: &HashMap<String, Column>,
    face: &HashMap<String, Column>,
    f: &[[u32; 3]],
    corner_of: &[(usize, [usize; 3])],
    face_offsets: &[usize],
) -> Result<Option<Vec<[[f64; 2]; 3]>>, IoError> {
    let whole = |msg: String| IoError::malformed(path, At::Whole, msg);
    // Per-vertex UVs.
    for [a, b] in [["u", "v"], ["s", "t"], ["texture_u", "texture_v"]] {
        if let (Some(u), Some(w)) = (vertex.get(a), vertex.get(b)) {
            return Ok(Some(f.iter().map(|t| t.map(|i| [u.values[i as usize], w.values[i as usize]])).collect()));
        }
    }
    // Per-corner `texcoord` lists: 2 numbers per polygon corner.
    if let Some(tc) = face.get("texcoord") {
        let off = tc.offsets.as_ref().ok_or_else(|| whole("'texcoord' is not a list".into()))?;
        let mut uv = Vec::with_capacity(f.len());
        for (fi, corners) in corner_of {
            let n = face_offsets[fi + 1] - face_offsets[*fi];
            if off[fi + 1] - off[*fi] != 2 * n {
                return Err(whole(format!("face {fi}: texcoord has {} numbers, expected {}", off[fi + 1] - off[*fi], 2 * n)));
            }
            uv.push(corners.map(|c| {
                let k = off[*fi] + 2 * (c - face_offsets[*fi]);
                [tc.values[k], tc.values[k + 1]]
            }));
        }
        return Ok(Some(uv));
    }
    // Artec: per-face indices into a separate table of texture vertices.
    if let (Some(tv), Some(tf)) = (cols.get("multi_texture_vertex"), cols.get("multi_texture_face")) {
        let (u, w) = match (tv.get("u"), tv.get("v")) {
            (Some(u), Some(w)) => (u, w),
            _ => return Err(whole("multi_texture_vertex has no 'u' and 'v' properties".into())),
        };
        let idx = tf.get("texture_vertex_indices").ok_or_else(|| whole("multi_texture_face has no 'texture_vertex_indices' list".into()))?;
        let off = idx.offsets.as_ref().ok_or_else(|| whole("'texture_vertex_indices' is not a list".into()))?;
        if off.len() != face_offsets.len() {
            return Err(whole(format!("{} multi_texture_face entries for {} faces", off.len() - 1, face_offsets.len() - 1)));
        }
        let ntv = u.values.len();
        let mut uv = Vec::with_capacity(f.len());
        for (fi, corners) in corner_of {
            if off[fi + 1] - off[*fi] != face_offsets[fi + 1] - face_offsets[*fi] {
                return Err(whole(format!("face {fi}: texture corners do not match its vertex corners")));
            }
            let mut tri = [[0.0; 2]; 3];
            for (k, c) in corners.iter().enumerate() {
                let t = idx.values[off[*fi] + (c - face_offsets[*fi])];
                if !(t >= 0.0 && t.fract() == 0.0 && (t as usize) < ntv) {
                    return Err(whole(format!("face {fi} refers to texture vertex {t}, but there are {ntv}")));
                }
                tri[k] = [u.values[t as usize], w.values[t as usize]];
            }
            uv.push(tri);
        }
        return Ok(Some(uv));
    }
    Ok(None)
}

/// Writes `mesh` as binary little-endian PLY: double coordinates, `uchar` colours if
/// present, and per-corner `texcoord` lists if the mesh has UVs.
pub fn write_ply(path: &Path, mesh: &SurfaceMesh, texture_name: Option<&str>) -> Result<(), IoError> {
    write_atomic(path, |w| {
        writeln!(w, "ply\nformat binary_little_endian 1.0\ncomment written by eitmesh")?;
        if let (Some(t), Some(_)) = (texture_name, &mesh.uv) {
            writeln!(w, "comment TextureFile {t}")?;
        }
        writeln!(w, "element vertex {}", mesh.v.len())?;
        writeln!(w, "property double x\nproperty double y\nproperty double z")?;
        if mesh.colour.is_some() {
            writeln!(w, "property uchar red\nproperty uchar green\nproperty uchar blue")?;
        }
        writeln!(w, "element face {}\nproperty list uchar int vertex_indices", mesh.f.len())?;
        if mesh.uv.is_some() {
            writeln!(w, "property list uchar float texcoord")?;
        }
        writeln!(w, "end_header")?;
        for (i, p) in mesh.v.iter().enumerate() {
            for c in p {
                w.write_all(&c.to_le_bytes())?;
            }
            if let Some(col) = &mesh.colour {
                w.write_all(&col[i])?;
            }
        }
        for (t, tri) in mesh.f.iter().enumerate() {
            w.write_all(&[3])?;
            for &i in tri {
                w.write_all(&(i as i32).to_le_bytes())?;
            }
            if let Some(uv) = &mesh.uv {
                w.write_all(&[6])?;
                for c in &uv[t] {
                    w.write_all(&(c[0] as f32).to_le_bytes())?;
                    w.write_all(&(c[1] as f32).to_le_bytes())?;
                }
            }
        }
        Ok(())
    })
}
