//! DOT (Graphviz) pictures of a task graph, coloured by node kind as in Simonič 2024, Fig. 1.
//!
//! Nodes are pinned at their world x–y position (`pos="x,y!"`, in inches, scaled by
//! [`DotConfig::inches_per_m`] or more, so that nodes lie at least
//! [`DotConfig::min_node_spacing_in`] apart) and the graph asks for the `neato` layout, so
//! `dot -Tsvg graph.dot` draws the maze as it lies. Height is drawn as a receding axis at
//! full scale (a cavalier projection): z moves a node by z·(cos 45°, sin 45°), so a place
//! below another (the bottom of a gear lever's push-down, a door handle pressed down) is
//! drawn below and to the left of it rather than hidden behind it; nodes in the plane z = 0
//! lie where they are. `splines=curved` bends the two directions of a tube apart so their
//! labels do not sit on each other. (`overlap=false` is deliberately absent: it makes neato
//! rescale the pinned positions.)
//!
//! A node is labelled with its kind's letter and its id (`J1`: a junction, node 1). An edge
//! is labelled with the direction it travels, from its tail's pose to its head's (`+x`, or
//! `+x -z` for a diagonal), and its length; the search direction and probe of the pass that
//! found it, which may differ (a pass searching +x slides along a wall to −x), are in its
//! tooltip. The graph's label is a legend of the node kinds, and of the highlighted walk if
//! there is one ([`TaskGraph::to_dot_with_walk`]).

use std::fmt::Write;

use super::ids::EdgeId;
use super::task_graph::TaskGraph;
use crate::math::{rotation_vector, Pose};
use crate::spec::NodeKind;

/// Colour of the edges of a highlighted walk.
const WALK_COLOUR: &str = "#c0102a";

/// Letter of a node kind in labels: S start, J junction (decision), C corner (degree 1),
/// D dead end (degree 0), T target.
fn kind_letter(kind: NodeKind) -> char {
    match kind {
        NodeKind::Start => 'S',
        NodeKind::Decision => 'J',
        NodeKind::Degree1 => 'C',
        NodeKind::Degree0 => 'D',
        NodeKind::Target => 'T',
    }
}

/// The direction of travel from `from` to `to`: the signed coordinates (x, y, z, rx, ry, rz;
/// rotations as arc length on `lever_m`) whose change is at least half the largest, in that
/// order, e.g. `+x` or `+x -z`; `0` for two poses closer than a micrometre.
pub(crate) fn travel_direction(from: &Pose, to: &Pose, lever_m: f64) -> String {
    let d = to.position_m - from.position_m;
    let r = rotation_vector(&(to.orientation * from.orientation.inverse())) * lever_m;
    let parts = [
        ("x", d.x),
        ("y", d.y),
        ("z", d.z),
        ("rx", r.x),
        ("ry", r.y),
        ("rz", r.z),
    ];
    let largest = parts.iter().map(|(_, v)| v.abs()).fold(0.0, f64::max);
    if largest < 1e-6 {
        return "0".to_string();
    }
    parts
        .iter()
        .filter(|(_, v)| v.abs() >= 0.5 * largest)
        .map(|(name, v)| format!("{}{name}", if *v > 0.0 { '+' } else { '-' }))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `text` with the characters that HTML-like DOT labels treat specially escaped.
fn html(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            _ => s.push(c),
        }
    }
    s
}

/// How a DOT picture is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DotConfig {
    /// Least drawing scale: inches of picture per m of world (default 20: a 0.1 m maze cell
    /// is two inches, room for a node and the labels of both directions).
    pub inches_per_m: f64,
    /// The scale grows beyond `inches_per_m` until the two closest nodes drawn at different
    /// places are this far apart, in inches (default 1.0: a node and two edge labels), so
    /// that a small mechanism (a gear lever's 20 mm lanes) is drawn as legibly as a maze;
    /// at most 100 times `inches_per_m`. Nodes within 0.1 mm of each other (states of one
    /// place with different histories) are drawn on top of each other whatever the scale.
    pub min_node_spacing_in: f64,
}

impl Default for DotConfig {
    fn default() -> Self {
        DotConfig {
            inches_per_m: 20.0,
            min_node_spacing_in: 1.0,
        }
    }
}

impl DotConfig {
    /// The scale, in inches per m, at which nodes drawn at `places_m` (picture coordinates
    /// in m) are drawn: see [`DotConfig::min_node_spacing_in`].
    pub fn scale_for(&self, places_m: &[nalgebra::Vector2<f64>]) -> f64 {
        let mut closest_m = f64::INFINITY;
        for (i, a) in places_m.iter().enumerate() {
            for b in &places_m[i + 1..] {
                let d = (a - b).norm();
                if d > 1e-4 && d < closest_m {
                    closest_m = d;
                }
            }
        }
        let wanted = self.min_node_spacing_in / closest_m;
        if wanted.is_finite() {
            wanted.clamp(self.inches_per_m, 100.0 * self.inches_per_m)
        } else {
            self.inches_per_m
        }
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
        self.to_dot_with_walk(config, &[])
    }

    /// [`TaskGraph::to_dot`] with the edges of `walk` (a learned policy's walk, say) drawn
    /// bold in red and named in the legend; ids not in the graph are ignored.
    pub fn to_dot_with_walk(&self, config: &DotConfig, walk: &[EdgeId]) -> String {
        let mut s = String::new();
        let w = &self.config().world;
        let title = format!(
            "{} ({}), κ = {}: {} nodes, {} edges",
            w.name,
            w.hash,
            self.kappa(),
            self.node_count(),
            self.edge_count()
        );
        let mut legend = String::new();
        for (kind, name) in [
            (NodeKind::Start, "start"),
            (NodeKind::Decision, "junction"),
            (NodeKind::Degree1, "corner"),
            (NodeKind::Degree0, "dead end"),
            (NodeKind::Target, "target"),
        ] {
            let _ = write!(
                legend,
                "<td bgcolor=\"{}\" border=\"1\">{} {name}</td>",
                kind.colour(),
                kind_letter(kind)
            );
        }
        let walk_note = if walk.is_empty() {
            String::new()
        } else {
            format!(
                "<tr><td colspan=\"5\"><font color=\"{WALK_COLOUR}\">bold red: the learned walk, {} edges</font></td></tr>",
                walk.len()
            )
        };
        // Writing to a String cannot fail.
        let _ = writeln!(s, "digraph {} {{", quote(&w.name));
        let _ = writeln!(
            s,
            "    graph [layout=neato, splines=curved, outputorder=edgesfirst, fontname=\"Helvetica\", fontsize=10, labelloc=b, label=<<table border=\"0\" cellspacing=\"3\"><tr><td colspan=\"5\">{}</td></tr><tr>{legend}</tr>{walk_note}<tr><td colspan=\"5\">edges: the direction they travel and their length</td></tr></table>>];",
            html(&title)
        );
        let _ = writeln!(
            s,
            "    node [shape=circle, style=filled, fixedsize=true, width=0.35, fontname=\"Helvetica\", fontsize=10];"
        );
        let _ = writeln!(
            s,
            "    edge [fontname=\"Helvetica\", fontsize=7, arrowsize=0.6];"
        );
        // A cavalier projection: z recedes at 45°.
        let drawn = |p: &crate::math::Vec3| {
            p.xy() + nalgebra::Vector2::repeat(p.z * std::f64::consts::FRAC_1_SQRT_2)
        };
        let places: Vec<_> = self
            .nodes()
            .map(|(_, n)| drawn(&n.state.pose.position_m))
            .collect();
        let inches_per_m = config.scale_for(&places);
        for (id, n) in self.nodes() {
            let p = drawn(&n.state.pose.position_m) * inches_per_m;
            let _ = writeln!(
                s,
                "    n{} [label=\"{}{}\", fillcolor={}, pos=\"{:.4},{:.4}!\", tooltip={}];",
                id.0,
                kind_letter(n.kind()),
                id.0,
                n.kind().colour(),
                p.x,
                p.y,
                quote(&format!(
                    "n{}: {:?} at ({:.4}, {:.4}, {:.4}) m",
                    id.0,
                    n.kind(),
                    n.state.pose.position_m.x,
                    n.state.pose.position_m.y,
                    n.state.pose.position_m.z
                ))
            );
        }
        let lever_m = self.config().lever_m;
        for (id, a, b, e) in self.edges() {
            let travel = match (self.node(a), self.node(b)) {
                (Some(ta), Some(tb)) => travel_direction(&ta.state.pose, &tb.state.pose, lever_m),
                _ => "?".to_string(),
            };
            let style = if walk.contains(&id) {
                format!(", color=\"{WALK_COLOUR}\", fontcolor=\"{WALK_COLOUR}\", penwidth=2.5")
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                "    n{} -> n{} [label={}, tooltip={}{style}];",
                a.0,
                b.0,
                quote(&format!("{travel}\n{:.3} m", e.length_m)),
                quote(&format!(
                    "e{}: n{} -> n{}, found searching {} with probe {}",
                    id.0, a.0, b.0, e.direction, e.probe
                ))
            );
        }
        s.push_str("}\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Quat, Vec3};

    fn at(x: f64, y: f64, z: f64) -> Pose {
        Pose::from_position(Vec3::new(x, y, z))
    }

    #[test]
    fn travel_direction_names_the_coordinates_that_change_most() {
        let o = at(0.0, 0.0, 0.0);
        assert_eq!(travel_direction(&o, &at(-0.2, 0.001, 0.0), 0.05), "-x");
        assert_eq!(travel_direction(&o, &at(0.1, 0.0, -0.08), 0.05), "+x -z");
        assert_eq!(travel_direction(&o, &at(0.0, 0.0, 0.0), 0.05), "0");
        // A quarter turn about z on a 0.03 m lever is 0.047 m of arc: more than 0.01 m of z.
        let turned = Pose {
            position_m: Vec3::new(0.0, 0.0, 0.01),
            orientation: Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2),
        };
        assert_eq!(travel_direction(&o, &turned, 0.03), "+rz");
    }

    #[test]
    fn html_escapes_what_dot_labels_treat_specially() {
        assert_eq!(html("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }
}
