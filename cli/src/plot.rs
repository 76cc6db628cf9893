//! Pictures: the wrench-feasible workspace with the frame, anchors, cables and body at home
//! (the paper's Fig. 4), as SVG.

use plotters::prelude::*;
use std::path::Path;
use taut_model::Robot;
use taut_model::kinematics::cable_states;
use taut_model::pose::{angles, position, rotation};
use taut_model::workspace::WorkspaceMap;

/// Light green for feasible cells.
const FEASIBLE: RGBColor = RGBColor(150, 210, 150);
/// Steel blue for the body.
const BODY: RGBColor = RGBColor(40, 80, 160);
/// Dark grey for cables.
const CABLE: RGBColor = RGBColor(90, 90, 90);

/// Draws `map` with the robot at home into an SVG file at `path`.
pub fn workspace_svg(robot: &Robot, map: &WorkspaceMap, path: &Path) -> Result<(), String> {
    let g = &map.grid;
    let (wx, wz) = (g.x_range.1 - g.x_range.0, g.z_range.1 - g.z_range.0);
    let pad = 0.08 * wx.max(wz);
    let (x0, x1) = (g.x_range.0 - pad, g.x_range.1 + pad);
    // Extra room above the frame for the legend.
    let (z0, z1) = (g.z_range.0 - pad, g.z_range.1 + 2.6 * pad);
    // Pixel size with the frame's aspect ratio, about 900 px on the longer side.
    let scale = 820.0 / (x1 - x0).max(z1 - z0);
    let width = ((x1 - x0) * scale) as u32 + 110;
    let height = ((z1 - z0) * scale) as u32 + 110;
    let root = SVGBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let deg = g.orientation.map(f64::to_degrees);
    let caption = format!(
        "{}: wrench-feasible workspace at ({:.0}°, {:.0}°, {:.0}°), u in [{}, {}] N",
        robot.name, deg[0], deg[1], deg[2], robot.limits.u_min, robot.limits.u_max
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, z0..z1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("z [m]")
        .disable_mesh()
        .draw()
        .map_err(|e| e.to_string())?;

    let (hx, hz) = (g.dx() / 2.0, g.dz() / 2.0);
    let cells = (0..g.nz)
        .flat_map(|k| (0..g.nx).map(move |i| (i, k)))
        .filter(|&(i, k)| map.is_feasible(i, k))
        .map(|(i, k)| {
            let (x, z) = (g.x(i), g.z(k));
            Rectangle::new([(x - hx, z - hz), (x + hx, z + hz)], FEASIBLE.filled())
        });
    chart
        .draw_series(cells)
        .map_err(|e| e.to_string())?
        .label("feasible body-centre positions (static load)")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], FEASIBLE.filled()));

    // The frame: the anchors' bounding box.
    let frame = vec![
        (g.x_range.0, g.z_range.0),
        (g.x_range.1, g.z_range.0),
        (g.x_range.1, g.z_range.1),
        (g.x_range.0, g.z_range.1),
        (g.x_range.0, g.z_range.0),
    ];
    chart
        .draw_series(std::iter::once(PathElement::new(
            frame,
            BLACK.stroke_width(2),
        )))
        .map_err(|e| e.to_string())?;

    // Cables at home.
    let states = cable_states(robot, &robot.home);
    chart
        .draw_series(robot.cables.iter().zip(&states).map(|(c, s)| {
            PathElement::new(
                vec![
                    (c.anchor[0], c.anchor[2]),
                    (s.attachment_world[0], s.attachment_world[2]),
                ],
                CABLE.stroke_width(1),
            )
        }))
        .map_err(|e| e.to_string())?
        .label("cables at home")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 12, y)], CABLE));

    // The body's box outline at home, its 12 edges projected onto x–z.
    let r = rotation(angles(&robot.home));
    let p = position(&robot.home);
    let corners = robot.body_corners();
    let corner = |bits: usize| {
        let w = p + r * corners[bits];
        (w[0], w[2])
    };
    let edges = (0..8usize).flat_map(|a| {
        [1usize, 2, 4]
            .into_iter()
            .filter(move |bit| a & bit == 0)
            .map(move |bit| (a, a | bit))
    });
    chart
        .draw_series(
            edges.map(|(a, b)| PathElement::new(vec![corner(a), corner(b)], BODY.stroke_width(2))),
        )
        .map_err(|e| e.to_string())?
        .label("body at home")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 12, y)], BODY.stroke_width(2)));

    // Anchors with their cable names; anchors that project onto the same x–z point (a
    // spatial frame seen from the front) share one label.
    let mut labels: Vec<((f64, f64), Vec<String>)> = Vec::new();
    for c in &robot.cables {
        let at = (c.anchor[0], c.anchor[2]);
        let tol = 1e-6 * (1.0 + wx.max(wz));
        match labels
            .iter_mut()
            .find(|(p, _)| (p.0 - at.0).abs() < tol && (p.1 - at.1).abs() < tol)
        {
            Some((_, names)) => names.push(format!("A{}", c.name)),
            None => labels.push((at, vec![format!("A{}", c.name)])),
        }
    }
    chart
        .draw_series(labels.into_iter().map(|(at, names)| {
            EmptyElement::at(at)
                + Circle::new((0, 0), 5, BLACK.filled())
                + Text::new(names.join("/"), (8, -16), ("sans-serif", 14))
        }))
        .map_err(|e| e.to_string())?;

    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperMiddle)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}
