//! Scans of a URDF's raw XML that the URDF parser does not give: the nesting depth and element counts (checked
//! before parsing), revolute and prismatic joints without `<limit>`, and tsbench's optional `<gravity>` element.

use crate::error::ModelError;
use nalgebra::Vector3;
use std::path::Path;

/// Default gravitational acceleration [m/s²].
pub const STANDARD_GRAVITY: f64 = 9.81;

/// What a cheap scan of the XML finds before the parser sees the text: the nesting depth and the number of
/// `<joint>` and `<link>` elements.
#[derive(Default)]
pub struct XmlShape {
    pub depth: usize,
    pub joints: usize,
    pub links: usize,
}

pub fn xml_shape(text: &str) -> XmlShape {
    let mut shape = XmlShape::default();
    let (mut depth, mut deepest) = (0usize, 0usize);
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'<' {
            let close = text[i..].find('>').map(|k| i + k).unwrap_or(b.len() - 1);
            let tag = &text[i + 1..close];
            if tag.starts_with('/') {
                depth = depth.saturating_sub(1);
            } else if !(tag.starts_with('?') || tag.starts_with('!')) {
                let name = tag.split(|c: char| c.is_whitespace() || c == '/').next();
                match name {
                    Some("joint") => shape.joints += 1,
                    Some("link") => shape.links += 1,
                    _ => {}
                }
                if !tag.ends_with('/') {
                    depth += 1;
                    deepest = deepest.max(depth);
                }
            }
            i = close + 1;
        } else {
            i += 1;
        }
    }
    shape.depth = deepest;
    shape
}

/// The revolute and prismatic joints (children of `<robot>`) that have no `<limit>` element, which the URDF
/// format requires of them (a parser's default of [0, 0] would hold them still without a word).
pub fn joints_without_limit(text: &str) -> Vec<String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut depth = 0usize;
    let mut current: Option<(String, bool)> = None;
    let mut missing = Vec::new();
    let attr = |e: &quick_xml::events::BytesStart, key: &[u8]| -> Option<String> {
        e.attributes()
            .flatten()
            .find(|a| a.key.as_ref() == key)
            .and_then(|a| String::from_utf8(a.value.into_owned()).ok())
    };
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) => {
                depth += 1;
                if depth == 2 && e.name().as_ref() == b"joint" {
                    let kind = attr(&e, b"type").unwrap_or_default();
                    if kind == "revolute" || kind == "prismatic" {
                        current = Some((attr(&e, b"name").unwrap_or_default(), false));
                    }
                } else if depth == 3 && e.name().as_ref() == b"limit" {
                    if let Some(c) = current.as_mut() {
                        c.1 = true;
                    }
                }
            }
            Ok(Event::Empty(e)) => {
                if depth == 2 && e.name().as_ref() == b"limit" {
                    if let Some(c) = current.as_mut() {
                        c.1 = true;
                    }
                } else if depth == 1 && e.name().as_ref() == b"joint" {
                    let kind = attr(&e, b"type").unwrap_or_default();
                    if kind == "revolute" || kind == "prismatic" {
                        missing.push(attr(&e, b"name").unwrap_or_default());
                    }
                }
            }
            Ok(Event::End(_)) => {
                if depth == 2 {
                    if let Some((name, false)) = current.take() {
                        missing.push(name);
                    }
                    current = None;
                }
                depth = depth.saturating_sub(1);
            }
            Ok(Event::Eof) | Err(_) => break,
            _ => {}
        }
    }
    missing
}

/// Read the optional tsbench `<gravity xyz="…"/>` element under `<robot>`.
pub fn parse_gravity(text: &str, path: &Path) -> Result<Vector3<f64>, ModelError> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut depth = 0usize;
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) => {
                if depth == 1 && e.name().as_ref() == b"gravity" {
                    return gravity_attr(&e, path);
                }
                depth += 1;
            }
            Ok(Event::Empty(e)) => {
                if depth == 1 && e.name().as_ref() == b"gravity" {
                    return gravity_attr(&e, path);
                }
            }
            Ok(Event::End(_)) => depth = depth.saturating_sub(1),
            Ok(Event::Eof) => break,
            Ok(_) => {}
            Err(e) => {
                return Err(ModelError::Read {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                })
            }
        }
    }
    Ok(Vector3::new(0.0, 0.0, -STANDARD_GRAVITY))
}

fn gravity_attr(
    e: &quick_xml::events::BytesStart,
    path: &Path,
) -> Result<Vector3<f64>, ModelError> {
    let bad = || ModelError::Structure {
        path: path.to_path_buf(),
        message: "<gravity> needs xyz=\"gx gy gz\" with three finite numbers [m/s²]".into(),
    };
    let attr = e
        .try_get_attribute("xyz")
        .map_err(|_| bad())?
        .ok_or_else(bad)?;
    let s = String::from_utf8_lossy(&attr.value).into_owned();
    let v: Vec<f64> = s
        .split_whitespace()
        .map(|t| t.parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(bad());
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}
