//! The trial figure, after the paper's Figure 2: a top view of the table
//! with the true boxes, the plans' hypothesis boxes, the paddle's path with
//! its pushes marked, and a few rays of the first and last scans.
//!
//! Elements by `class`: `true-box-start` and `true-box` (2 polygons each:
//! the true boxes at the start and at the end), `hypothesis-box` (2
//! polygons per plan), `paddle-path` (1 polyline), `plan-path` (1 polyline
//! per plan: the hypothesis's nominal tip path), `push` (1 circle per
//! push: where the paddle first touched the occluder), `ray` (lines),
//! `paddle` (2 polygons: start and end).

use nalgebra::Point2;

use super::svg::{Anchor, Panel, Style, Svg, ticks};
use super::view::TrialView;
use crate::SimError;
use crate::trial::{TrialConfig, TrialResult};

const TARGET: &str = "#2e9e4f";
const OCCLUDER: &str = "#4a63c9";
const HYPOTHESIS: &str = "#d62728";
const PLAN: &str = "#b03cb0";
const RAY: &str = "#ff9f40";

/// Rays drawn per scan (evenly spaced over the fan).
const RAYS_PER_SCAN: usize = 8;

/// The trial figure of `result` (ran with `config`) as an SVG document (an
/// error if `config`'s laser settings are invalid).
pub fn trial_figure_svg(config: &TrialConfig, result: &TrialResult) -> Result<String, SimError> {
    let view = TrialView::new(config, result)?;
    let trace = &result.trace;

    // What to draw, in metres.
    let start_boxes = trace
        .first()
        .map(|u| view.true_boxes(u))
        .unwrap_or(super::view::BoxPair {
            target: result.scene.target,
            occluder: result.scene.occluder,
        });
    let end_boxes = trace.last().map_or(start_boxes, |u| view.true_boxes(u));
    let hypotheses: Vec<_> = result
        .plans
        .iter()
        .filter_map(|p| TrialView::plan_hypothesis(p).map(|h| (p, h)))
        .map(|(p, h)| {
            let on = view.on_line(&result.line_of_plan(p));
            on.rectangles(&on.boxes_at(&h))
        })
        .collect();
    let path: Vec<Point2<f64>> = trace.iter().map(TrialView::tip).collect();
    let mut pushes = Vec::new();
    let mut before = false;
    for u in trace {
        if u.pushing_occluder && !before {
            pushes.push(TrialView::tip(u));
        }
        before = u.pushing_occluder;
    }
    let scans: Vec<_> = [trace.first(), trace.last()]
        .into_iter()
        .flatten()
        .map(|u| {
            let rays = view.rays(u, true);
            let every = (rays.len() / RAYS_PER_SCAN).max(1);
            rays.into_iter().step_by(every).collect::<Vec<_>>()
        })
        .collect();
    let paddles: Vec<_> = [path.first(), path.last()]
        .into_iter()
        .flatten()
        .map(|tip| view.paddle.rectangle(tip).corners())
        .collect();

    // Extent.
    let mut all: Vec<Point2<f64>> = Vec::new();
    for boxes in [&start_boxes, &end_boxes] {
        for r in view.rectangles(boxes) {
            all.extend(r.corners());
        }
    }
    for h in &hypotheses {
        all.extend(h.iter().flat_map(|r| r.corners()));
    }
    all.extend(&path);
    all.extend(paddles.iter().flatten());
    all.extend(scans.iter().flatten().flat_map(|(a, b)| [*a, *b]));
    for p in &result.plans {
        all.extend(p.nominal_tip_path.iter().map(|q| Point2::new(q[0], q[1])));
    }
    let finite: Vec<_> = all
        .into_iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .collect();
    let fold = |f: fn(&Point2<f64>) -> f64, min: bool| {
        finite.iter().map(f).fold(
            if min {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            },
            |a, b| if min { a.min(b) } else { a.max(b) },
        )
    };
    let margin = 0.03;
    let (mut x0, mut x1) = (fold(|p| p.x, true) - margin, fold(|p| p.x, false) + margin);
    let (mut y0, mut y1) = (fold(|p| p.y, true) - margin, fold(|p| p.y, false) + margin);
    if !(x1 > x0 && y1 > y0) {
        (x0, x1, y0, y1) = (-0.5, 0.5, -0.2, 0.8);
    }

    let (width, height) = (720.0, 640.0);
    let mut svg = Svg::new(width, height);
    let panel = Panel::equal_aspect(
        70.0,
        40.0,
        width - 250.0,
        height - 100.0,
        (x0, x1),
        (y0, y1),
    );
    let xt = ticks(x0, x1, 6);
    let yt = ticks(y0, y1, 6);
    let s = &result.summary;
    let title = format!(
        "{} seed {}: final error {:.1} cm, {} updates, {} plans, {} pushes",
        s.contingency,
        s.seed,
        100.0 * s.final_error_m,
        s.filter_updates,
        result.plans.len(),
        s.pushes
    );
    panel.axes(
        &mut svg,
        &xt,
        &yt,
        &|v| format!("{v:.2}"),
        ("x (m)", "y (m)", &title),
    );
    let px = |p: &Point2<f64>| panel.at(p.x, p.y);

    for (rects, class, style) in [
        (
            view.rectangles(&start_boxes),
            "true-box-start",
            Style::stroke("#888888", 1.0).dashed("4 3"),
        ),
        (
            view.rectangles(&end_boxes),
            "true-box",
            Style::stroke("black", 1.2).opacity(0.55),
        ),
    ] {
        for (r, fill) in rects.iter().zip([TARGET, OCCLUDER]) {
            let style = if class == "true-box" {
                style.clone().filled(fill)
            } else {
                style.clone()
            };
            let pts: Vec<_> = r.corners().iter().map(px).collect();
            svg.polygon(class, &pts, &style);
        }
    }
    let n = hypotheses.len().max(1) as f64;
    for (i, rects) in hypotheses.iter().enumerate() {
        let style = Style::stroke(HYPOTHESIS, 1.0)
            .dashed("5 3")
            .opacity(0.35 + 0.65 * (i + 1) as f64 / n);
        for r in rects {
            let pts: Vec<_> = r.corners().iter().map(px).collect();
            svg.polygon("hypothesis-box", &pts, &style);
        }
    }
    for scan in &scans {
        for (a, b) in scan {
            svg.line("ray", px(a), px(b), &Style::stroke(RAY, 0.8));
            svg.circle(
                "ray-end",
                px(b),
                1.8,
                &Style::stroke("none", 0.0).filled(RAY),
            );
        }
    }
    for p in &result.plans {
        let pts: Vec<_> = p
            .nominal_tip_path
            .iter()
            .map(|q| panel.at(q[0], q[1]))
            .collect();
        svg.polyline("plan-path", &pts, &Style::stroke(PLAN, 1.0).dashed("2 2"));
    }
    for corners in &paddles {
        let pts: Vec<_> = corners.iter().map(px).collect();
        svg.polygon(
            "paddle",
            &pts,
            &Style::stroke("black", 0.8).filled("#444444").opacity(0.8),
        );
    }
    let pts: Vec<_> = path.iter().map(px).collect();
    svg.polyline("paddle-path", &pts, &Style::stroke("black", 1.6));
    for p in &pushes {
        svg.circle(
            "push",
            px(p),
            4.5,
            &Style::stroke("black", 0.8).filled(HYPOTHESIS),
        );
    }
    if let Some(tip) = path.last() {
        // (On a white halo: the last push's marker, of the same colour, is
        // often under it.)
        svg.cross("final-tip-halo", px(tip), 4.6, &Style::stroke("white", 3.4));
        svg.cross("final-tip", px(tip), 4.0, &Style::stroke(HYPOTHESIS, 1.6));
    }

    // Legend.
    let lx = panel.left + panel.width + 20.0;
    let mut ly = 60.0;
    let mut entry = |svg: &mut Svg, label: &str, draw: &dyn Fn(&mut Svg, f64, f64)| {
        draw(svg, lx, ly);
        svg.text((lx + 30.0, ly + 4.0), 11.0, Anchor::Start, 0.0, label);
        ly += 20.0;
    };
    let swatch = |fill: &'static str, style: Style| {
        move |svg: &mut Svg, x: f64, y: f64| {
            svg.rect(
                "legend",
                (x, y - 6.0),
                (22.0, 12.0),
                &style.clone().filled(fill),
            )
        }
    };
    entry(
        &mut svg,
        "target, true (end)",
        &swatch(TARGET, Style::stroke("black", 1.0).opacity(0.55)),
    );
    entry(
        &mut svg,
        "occluder, true (end)",
        &swatch(OCCLUDER, Style::stroke("black", 1.0).opacity(0.55)),
    );
    entry(
        &mut svg,
        "true boxes at start",
        &swatch("none", Style::stroke("#888888", 1.0).dashed("4 3")),
    );
    entry(
        &mut svg,
        "plan hypotheses",
        &swatch("none", Style::stroke(HYPOTHESIS, 1.0).dashed("5 3")),
    );
    entry(&mut svg, "paddle path", &|svg: &mut Svg, x, y| {
        svg.line(
            "legend",
            (x, y),
            (x + 22.0, y),
            &Style::stroke("black", 1.6),
        )
    });
    entry(&mut svg, "planned tip paths", &|svg: &mut Svg, x, y| {
        svg.line(
            "legend",
            (x, y),
            (x + 22.0, y),
            &Style::stroke(PLAN, 1.0).dashed("2 2"),
        )
    });
    entry(&mut svg, "push (contact starts)", &|svg: &mut Svg, x, y| {
        svg.circle(
            "legend",
            (x + 11.0, y),
            4.5,
            &Style::stroke("black", 0.8).filled(HYPOTHESIS),
        )
    });
    entry(
        &mut svg,
        "scan rays (first, last)",
        &|svg: &mut Svg, x, y| svg.line("legend", (x, y), (x + 22.0, y), &Style::stroke(RAY, 0.8)),
    );
    entry(
        &mut svg,
        "paddle (start, end)",
        &swatch("#444444", Style::stroke("black", 0.8)),
    );
    entry(&mut svg, "final tip", &|svg: &mut Svg, x, y| {
        svg.cross(
            "legend",
            (x + 11.0, y),
            4.0,
            &Style::stroke(HYPOTHESIS, 1.6),
        )
    });
    Ok(svg.finish())
}
