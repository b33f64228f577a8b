//! DOT (Graphviz) pictures of a task graph, coloured by node kind as in Simonič 2024, Fig. 1.
//!
//! Nodes are pinned at their world x–y position (`pos="x,y!"`, in inches, scaled by
//! [`DotConfig::inches_per_m`]) and the graph asks for the `neato` layout, so
//! `dot -Tsvg graph.dot` draws the maze as it lies. Height is drawn as a receding axis at
//! full scale (a cavalier projection): z moves a node by z·(cos 45°, sin 45°), so a place
//! below another (the bottom of a gear lever's push-down, a door handle pressed down) is
//! drawn below and to the left of it rather than hidden behind it; nodes in the plane z = 0
//! lie where they are. Edges carry the search direction and probing wrench that found them
//! and their length; `splines=curved` bends the two directions of a tube apart so their
//! labels do not sit on each other. (`overlap=false` is deliberately absent: it makes neato
//! rescale the pinned positions.)

use std::fmt::Write;

use super::task_graph::TaskGraph;

/// How a DOT picture is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DotConfig {
    /// Drawing scale: inches of picture per m of world (default 20: a 0.1 m maze cell is two
    /// inches, room for a node and the labels of both directions).
    pub inches_per_m: f64,
}

impl Default for DotConfig {
    fn default() -> Self {
        DotConfig { inches_per_m: 20.0 }
    }
}

fn quote(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            _ => q.push(c),
        }
    }
    q.push('"');
    q
}

impl TaskGraph {
    /// The graph in DOT: one line per node (`n<ID> [...]`), one per edge, in id order.
    pub fn to_dot(&self, config: &DotConfig) -> String {
        let mut s = String::new();
        let w = &self.config().world;
        // Writing to a String cannot fail.
        let _ = writeln!(s, "digraph {} {{", quote(&w.name));
        let _ = writeln!(
            s,
            "    graph [layout=neato, splines=curved, outputorder=edgesfirst, fontname=\"Helvetica\", label={}];",
            quote(&format!(
                "{} ({}), κ = {}: {} nodes, {} edges",
                w.name,
                w.hash,
                self.kappa(),
                self.node_count(),
                self.edge_count()
            ))
        );
        let _ = writeln!(
            s,
            "    node [shape=circle, style=filled, fixedsize=true, width=0.35, fontname=\"Helvetica\", fontsize=10];"
        );
        let _ = writeln!(
            s,
            "    edge [fontname=\"Helvetica\", fontsize=7, arrowsize=0.6];"
        );
        for (id, n) in self.nodes() {
            let p = n.state.pose.position_m;
            let p = (p.xy() + nalgebra::Vector2::repeat(p.z * std::f64::consts::FRAC_1_SQRT_2))
                * config.inches_per_m;
            let _ = writeln!(
                s,
                "    n{} [label=\"{}\", fillcolor={}, pos=\"{:.4},{:.4}!\", tooltip={}];",
                id.0,
                id.0,
                n.kind().colour(),
                p.x,
                p.y,
                quote(&format!(
                    "{:?} at ({:.4}, {:.4}, {:.4}) m",
                    n.kind(),
                    n.state.pose.position_m.x,
                    n.state.pose.position_m.y,
                    n.state.pose.position_m.z
                ))
            );
        }
        for (_, a, b, e) in self.edges() {
            let _ = writeln!(
                s,
                "    n{} -> n{} [label={}];",
                a.0,
                b.0,
                quote(&format!("{} {}\n{:.3} m", e.direction, e.probe, e.length_m))
            );
        }
        s.push_str("}\n");
        s
    }
}
