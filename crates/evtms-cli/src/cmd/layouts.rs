//! `evtms layouts`: the built-in layouts, and the topology of one.

use crate::output::{out_dir, write_text};
use anyhow::Result;
use evtms_io::layouts::{builtin_layout_names, load_layout};
use evtms_study::diagram::{layout_svg, layout_text};
use std::path::PathBuf;

/// List the built-in layouts or show one's topology
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Option<Sub>,
}

#[derive(clap::Subcommand)]
enum Sub {
    /// Print a layout's topology and draw it (SVG)
    Show {
        /// Built-in name or layout TOML file
        #[arg(value_name = "NAME|FILE")]
        layout: String,
        /// Write the diagram to this SVG file (default: LAYOUT.svg in the current directory)
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
        /// Component library TOML (default: the layout's, else the built-in one)
        #[arg(long, value_name = "FILE")]
        components: Option<PathBuf>,
    },
}

pub fn run(a: Args) -> Result<()> {
    match a.command {
        None => {
            outln!("| layout | pumps | branches | nodes | description |");
            outln!("|---|---:|---:|---:|---|");
            for name in builtin_layout_names() {
                let l = load_layout(name, None)?.layout;
                let net = l.network();
                outln!(
                    "| {} | {} | {} | {} | {} |",
                    l.name,
                    net.pumps.len(),
                    net.branches.len(),
                    net.nodes.len(),
                    l.description
                );
            }
            Ok(())
        }
        Some(Sub::Show { layout, svg, components }) => {
            let l = load_layout(&layout, components.as_deref())?.layout;
            out!("{}", layout_text(&l));
            let path = svg.unwrap_or_else(|| PathBuf::from(format!("{}.svg", l.name)));
            if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                out_dir(parent)?;
            }
            write_text(&path, &layout_svg(&l))?;
            outln!("diagram: {}", path.display());
            Ok(())
        }
    }
}
