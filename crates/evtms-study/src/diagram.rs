//! Layout topology as text (a netlist) and as an SVG ladder diagram: one row per branch,
//! its elements in flow order, the end nodes as coloured tags (the same colour wherever a
//! node appears, so connections can be followed).

use evtms_core::circuit::Layout;
use evtms_core::units::m3s_to_lpm;
use std::fmt::Write;

/// The topology as text.
pub fn layout_text(layout: &Layout) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "layout {}: {}", layout.name, layout.description);
    let _ = writeln!(s, "nodes:");
    for n in &layout.nodes {
        let _ = writeln!(s, "  {:<14} {:.2} l", n.name, n.volume * 1e3);
    }
    let _ = writeln!(s, "branches (positive flow from → to):");
    for (bi, b) in layout.branches.iter().enumerate() {
        let min = layout.branch_min_flow(bi);
        let req = if min > 0.0 { format!("  [≥ {:.0} l/min]", m3s_to_lpm(min)) } else { String::new() };
        let chain: Vec<String> = b.elements.iter().map(|e| format!("[{}: {}]", e.name, e.component.label())).collect();
        let _ = writeln!(
            s,
            "  {}{}:\n    {} → {} → {}",
            b.name,
            req,
            layout.nodes[b.from].name,
            chain.join(" → "),
            layout.nodes[b.to].name
        );
    }
    s
}

const NODE_COLORS: [&str; 10] =
    ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The topology as an SVG ladder diagram.
pub fn layout_svg(layout: &Layout) -> String {
    let row_h = 58.0;
    let box_w = 112.0;
    let gap = 16.0;
    let left = 150.0;
    let max_el = layout.branches.iter().map(|b| b.elements.len()).max().unwrap_or(1) as f64;
    let width = left + max_el * (box_w + gap) + 170.0;
    let height = 90.0 + row_h * layout.branches.len() as f64 + 40.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" font-family="DejaVu Sans, sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="white"/>"##);
    let _ = writeln!(
        s,
        r#"<text x="16" y="26" font-size="17">layout {}: {}</text>"#,
        esc(&layout.name),
        esc(&layout.description)
    );
    let _ = writeln!(
        s,
        r##"<text x="16" y="48" fill="#555">one row per branch (flow left to right); coloured tags are nodes; pumps guarantee the minimum flows of the branches they name</text>"##
    );
    for (bi, b) in layout.branches.iter().enumerate() {
        let y = 80.0 + row_h * bi as f64;
        let cy = y + 18.0;
        let tag = |s: &mut String, x: f64, n: usize| {
            let c = NODE_COLORS[n % NODE_COLORS.len()];
            let _ =
                writeln!(s, r#"<rect x="{:.0}" y="{:.0}" width="92" height="22" rx="11" fill="{c}"/>"#, x, cy - 11.0);
            let _ = writeln!(
                s,
                r#"<text x="{:.0}" y="{:.0}" fill="white" text-anchor="middle">{}</text>"#,
                x + 46.0,
                cy + 4.0,
                esc(&layout.nodes[n].name)
            );
        };
        let _ = writeln!(s, r##"<text x="16" y="{:.0}" fill="#333">{}</text>"##, y + 46.0, esc(&b.name));
        tag(&mut s, 40.0, b.from);
        let x_end = left + b.elements.len() as f64 * (box_w + gap);
        let _ = writeln!(
            s,
            r##"<line x1="132" y1="{cy:.0}" x2="{:.0}" y2="{cy:.0}" stroke="#444" stroke-width="2"/>"##,
            x_end + 8.0
        );
        for (k, e) in b.elements.iter().enumerate() {
            let x = left + k as f64 * (box_w + gap);
            let (fill, stroke) = e.component.colors();
            let pump = matches!(e.component.flow(1.0).element, evtms_core::component::HydraulicElement::Pump { .. });
            let rx = if pump { 18 } else { 4 };
            let _ = writeln!(
                s,
                r#"<rect x="{x:.0}" y="{:.0}" width="{box_w:.0}" height="30" rx="{rx}" fill="{fill}" stroke="{stroke}" stroke-width="1.5"/>"#,
                cy - 15.0
            );
            let _ = writeln!(
                s,
                r#"<text x="{:.0}" y="{:.0}" text-anchor="middle">{}</text>"#,
                x + box_w / 2.0,
                cy - 2.0,
                esc(&e.name)
            );
            let label = e.component.label();
            let short: String = label.chars().take(20).collect();
            let _ = writeln!(
                s,
                r##"<text x="{:.0}" y="{:.0}" text-anchor="middle" fill="#555" font-size="9">{}</text>"##,
                x + box_w / 2.0,
                cy + 10.0,
                esc(&short)
            );
        }
        tag(&mut s, x_end + 10.0, b.to);
        let min = layout.branch_min_flow(bi);
        if min > 0.0 {
            let _ = writeln!(
                s,
                r##"<text x="{:.0}" y="{:.0}" fill="#333">≥ {:.0} l/min</text>"##,
                x_end + 110.0,
                cy + 4.0,
                m3s_to_lpm(min)
            );
        }
    }
    s.push_str("</svg>\n");
    s
}
