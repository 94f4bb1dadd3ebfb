//! Layout files (TOML): nodes, branches as ordered element chains, pumps with the branches
//! they serve, hose geometry. The five layouts of the paper ship built in (`A1 A2 B1 B2 B3`,
//! `resources/layouts/`) and are read by this same parser.
//!
//! ```toml
//! name = "B3"
//! description = "one pump per axle for the motors, one for the inverters"
//! # components = "my_components.toml"   # default: the built-in library
//!
//! [[node]]
//! name = "rad_in"
//! volume_l = 0.3
//!
//! [[branch]]
//! name = "radiator"
//! from = "rad_in"
//! to = "rad_out"
//! elements = [{ kind = "radiator", name = "radiator" }]
//!
//! [[branch]]
//! name = "front_motor_supply"
//! from = "rad_out"
//! to = "fm_split"
//! elements = [
//!   { kind = "pipe", name = "h_fms", length_m = 0.8, diameter_mm = 19, minor_loss = 1.5 },
//!   { kind = "pump", name = "pump_fm", model = "ecp65", serves = ["motor_FL", "motor_FR"] },
//! ]
//! ```

use crate::components::{load_components, read_value};
use crate::error::{InputError, line_of, toml_error};
use evtms_core::circuit::{BranchSpec, Layout, Library, NamedElement, NodeSpec, TopologyError};
use evtms_core::component::{Entries, ParamError, ParamSet};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Spanned;

/// The built-in layouts: name, description, text.
pub const BUILTIN_LAYOUTS: [(&str, &str); 5] = [
    ("A1", include_str!("../../../resources/layouts/A1.toml")),
    ("A2", include_str!("../../../resources/layouts/A2.toml")),
    ("B1", include_str!("../../../resources/layouts/B1.toml")),
    ("B2", include_str!("../../../resources/layouts/B2.toml")),
    ("B3", include_str!("../../../resources/layouts/B3.toml")),
];

/// Largest layout file read \[bytes\].
pub const MAX_FILE_BYTES: u64 = 4 << 20;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LayoutToml {
    name: String,
    #[serde(default)]
    description: String,
    components: Option<PathBuf>,
    #[serde(default)]
    node: Vec<NodeToml>,
    #[serde(default)]
    branch: Vec<BranchToml>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeToml {
    name: Spanned<String>,
    #[serde(default = "default_node_volume")]
    volume_l: Spanned<f64>,
    #[serde(default = "yes")]
    elastic: bool,
}

fn yes() -> bool {
    true
}

fn default_node_volume() -> Spanned<f64> {
    Spanned::new(0..0, 0.05)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BranchToml {
    name: Spanned<String>,
    from: Spanned<String>,
    to: Spanned<String>,
    elements: Vec<Spanned<toml::Table>>,
}

/// A layout and where it came from.
#[derive(Debug, Clone)]
pub struct LoadedLayout {
    /// the layout
    pub layout: Layout,
    /// file path or `built-in A1`
    pub origin: String,
    /// the text it was read from
    pub text: String,
}

/// Names of the built-in layouts.
pub fn builtin_layout_names() -> Vec<&'static str> {
    BUILTIN_LAYOUTS.iter().map(|(n, _)| *n).collect()
}

/// A built-in layout by name, or a layout file by path; `components` overrides the library.
pub fn load_layout(spec: &str, components: Option<&Path>) -> Result<LoadedLayout, InputError> {
    if let Some((name, text)) = BUILTIN_LAYOUTS.iter().find(|(n, _)| *n == spec) {
        let origin = format!("built-in layout {name}");
        let layout = parse_layout(&origin, text, None, components)?;
        return Ok(LoadedLayout { layout, origin, text: text.to_string() });
    }
    let path = Path::new(spec);
    if !path.exists() {
        return Err(InputError::new(
            spec,
            format!("no built-in layout of that name ({}) and no such file", builtin_layout_names().join(", ")),
        ));
    }
    let text = crate::read_text(path, MAX_FILE_BYTES)?;
    let layout = parse_layout(spec, &text, path.parent(), components)?;
    Ok(LoadedLayout { layout, origin: spec.to_string(), text })
}

/// Parses layout TOML; a relative `components` path in the file is relative to `base`; the
/// argument `components` (command line) takes precedence.
pub fn parse_layout(
    origin: &str,
    text: &str,
    base: Option<&Path>,
    components: Option<&Path>,
) -> Result<Layout, InputError> {
    let t: LayoutToml = toml::from_str(text).map_err(|e| toml_error(origin, text, &e))?;
    let lib_path = components.map(Path::to_path_buf).or_else(|| {
        t.components.as_ref().map(|p| match base {
            Some(b) if p.is_relative() => b.join(p),
            _ => p.clone(),
        })
    });
    let library = load_components(lib_path.as_deref())?;
    parse_layout_with(origin, text, t, base, library)
}

/// Parses layout TOML with the library `library`.
pub fn parse_layout_text_with(
    origin: &str,
    text: &str,
    base: Option<&Path>,
    library: Library,
) -> Result<Layout, InputError> {
    let t: LayoutToml = toml::from_str(text).map_err(|e| toml_error(origin, text, &e))?;
    parse_layout_with(origin, text, t, base, library)
}

fn parse_layout_with(
    origin: &str,
    text: &str,
    t: LayoutToml,
    base: Option<&Path>,
    library: Library,
) -> Result<Layout, InputError> {
    let at = |span: std::ops::Range<usize>, msg: String| {
        if span.is_empty() && span.start == 0 {
            InputError::new(origin, msg)
        } else {
            InputError::at(origin, line_of(text, span.start), msg)
        }
    };
    // nodes
    let mut node_index = BTreeMap::new();
    let mut nodes = Vec::new();
    for n in &t.node {
        if node_index.insert(n.name.get_ref().clone(), nodes.len()).is_some() {
            return Err(at(n.name.span(), format!("duplicate node name `{}`", n.name.get_ref())));
        }
        let v = *n.volume_l.get_ref();
        if !(v.is_finite() && (0.0..=1000.0).contains(&v)) {
            return Err(at(
                n.volume_l.span(),
                format!("node `{}`: volume_l = {v} must lie in 0…1000", n.name.get_ref()),
            ));
        }
        nodes.push(NodeSpec { name: n.name.get_ref().clone(), volume: v * 1e-3, elastic: n.elastic });
    }
    if nodes.is_empty() {
        return Err(InputError::new(origin, "no [[node]]: a layout needs nodes joined by branches"));
    }
    // branch names first (pumps refer to them)
    let mut branch_index = BTreeMap::new();
    for (i, b) in t.branch.iter().enumerate() {
        if branch_index.insert(b.name.get_ref().clone(), i).is_some() {
            return Err(at(b.name.span(), format!("duplicate branch name `{}`", b.name.get_ref())));
        }
    }
    let branch_names: Vec<String> = t.branch.iter().map(|b| b.name.get_ref().clone()).collect();
    let mut element_names: BTreeMap<String, ()> = BTreeMap::new();
    let mut branches = Vec::new();
    let mut lines: BTreeMap<String, usize> = BTreeMap::new();
    for b in &t.branch {
        let node = |s: &Spanned<String>, which: &str| {
            node_index.get(s.get_ref()).copied().ok_or_else(|| {
                at(s.span(), format!("branch `{}`: {which} node `{}` does not exist", b.name.get_ref(), s.get_ref()))
            })
        };
        let from = node(&b.from, "from")?;
        let to = node(&b.to, "to")?;
        lines.insert(format!("branch:{}", b.name.get_ref()), line_of(text, b.name.span().start));
        if b.elements.is_empty() {
            return Err(at(b.name.span(), format!("branch `{}` has no elements", b.name.get_ref())));
        }
        let mut elements = Vec::new();
        for se in &b.elements {
            let e = se.get_ref();
            let span = se.span();
            let word = |key: &str| match e.get(key) {
                Some(toml::Value::String(s)) => Ok(Some(s.clone())),
                None => Ok(None),
                Some(_) => Err(at(span.clone(), format!("element key `{key}` must be a string"))),
            };
            let Some(n) = word("name")? else {
                return Err(at(span.clone(), "element needs `name`".into()));
            };
            let Some(kind) = word("kind")? else {
                return Err(at(span.clone(), format!("element `{n}` needs `kind` ({})", library.registry.names())));
            };
            let Some(ty) = library.registry.get(&kind) else {
                return Err(at(
                    span.clone(),
                    format!("element `{n}`: unknown kind `{kind}` (known: {})", library.registry.names()),
                ));
            };
            if element_names.insert(n.clone(), ()).is_some() {
                return Err(at(span.clone(), format!("duplicate element name `{n}`")));
            }
            let model = word("model")?;
            let named = ty.entries() == Entries::Named;
            if named && model.is_none() {
                return Err(at(span.clone(), format!("element `{n}` (kind `{kind}`) needs `model`")));
            }
            let specs = ty.element_params();
            let mut params = ParamSet::new();
            for (key, v) in e {
                if matches!(key.as_str(), "name" | "kind") || (named && key == "model") {
                    continue;
                }
                let Some(spec) = specs.iter().find(|s| s.key == key) else {
                    return Err(at(
                        span.clone(),
                        format!("element `{n}`: key `{key}` does not apply to kind `{kind}`"),
                    ));
                };
                read_value(&mut params, spec, v, base).map_err(|e| at(span.clone(), element_msg(&n, &kind, &e)))?;
            }
            params.complete(specs).map_err(|e| {
                let msg = if e.message == "is required" {
                    format!("element `{n}` (kind `{kind}`) needs `{}`", e.key)
                } else {
                    element_msg(&n, &kind, &e)
                };
                at(span.clone(), msg)
            })?;
            let component = library
                .build(&kind, model.as_deref(), &params, &n, &branch_names)
                .map_err(|e| at(span.clone(), format!("element `{n}`: {e}")))?;
            lines.insert(format!("element:{n}"), line_of(text, span.start));
            elements.push(NamedElement { name: n, kind, entry: model.filter(|_| named), params, component });
        }
        branches.push(BranchSpec { name: b.name.get_ref().clone(), from, to, elements });
    }
    for n in &t.node {
        lines.insert(format!("node:{}", n.name.get_ref()), line_of(text, n.name.span().start));
    }
    let layout = Layout { name: t.name, description: t.description, nodes, branches, library: Arc::new(library) };
    layout.check().map_err(|e| {
        let line = match &e {
            TopologyError::Dangling { node, .. } | TopologyError::RigidNode(node) => lines.get(&format!("node:{node}")),
            TopologyError::Bridge { branch }
            | TopologyError::SelfLoop { branch, .. }
            | TopologyError::TwoPumps(branch) => lines.get(&format!("branch:{branch}")),
            TopologyError::LoopWithoutPump { loop_ } | TopologyError::NoElasticNode { loop_ } => {
                let first = loop_.split('`').nth(1).unwrap_or("");
                lines.get(&format!("branch:{first}"))
            }
            TopologyError::PumpServesNothing(e) | TopologyError::Uncooled(e) => lines.get(&format!("element:{e}")),
            _ => None,
        };
        match line {
            Some(&l) => InputError::at(origin, l, e.to_string()),
            None => InputError::new(origin, e.to_string()),
        }
    })?;
    Ok(layout)
}

fn element_msg(name: &str, kind: &str, e: &ParamError) -> String {
    format!("element `{name}` (kind `{kind}`): {} {}", e.key, e.message)
}
