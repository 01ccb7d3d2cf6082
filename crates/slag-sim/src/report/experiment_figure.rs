//! The experiment figure, after the paper's Figure 3(c, d): localisation
//! error (the MAP target corner's distance from the true corner) against
//! filter update, one line per trial, a red × at each trial's termination
//! (at its final error, the paddle tip's distance from the true corner),
//! easy and hard side by side on the same axes.
//!
//! Elements by `class`: `trial` (1 polyline per trial), `termination` (1
//! path per trial, the ×).

use std::path::Path;

use super::png::write_svg_png;
use super::svg::{Anchor, Panel, Style, Svg, ticks};
use crate::contingency::Contingency;
use crate::error::SimError;
use crate::experiment::{ErrorTrace, read_traces};
use crate::trial::TrialSummary;

/// Line colours, cycled over the trials of a panel.
const PALETTE: [&str; 6] = [
    "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#17becf", "#7f7f7f",
];

/// The figure of `traces` as an SVG document: a panel per contingency
/// (easy, then hard), both panels with the same axes.
pub fn experiment_figure_svg(traces: &[ErrorTrace]) -> String {
    let cm = |v: f64| 100.0 * v;
    let max_updates = traces
        .iter()
        .map(|t| t.map_error_m.len())
        .max()
        .unwrap_or(1)
        .max(2) as f64;
    // (Room right of the longest trial for its ×.)
    let x_max = max_updates * 1.03;
    let max_error = traces
        .iter()
        .flat_map(|t| {
            t.map_error_m
                .iter()
                .chain(std::iter::once(&t.final_error_m))
        })
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let y_max = (cm(max_error) * 1.05).max(1.0);

    let (width, height) = (980.0, 420.0);
    let mut svg = Svg::new(width, height);
    let panel_width = 0.5 * width - 90.0;
    for (k, (contingency, letter)) in [(Contingency::Easy, "c"), (Contingency::Hard, "d")]
        .into_iter()
        .enumerate()
    {
        let panel = Panel {
            left: 70.0 + k as f64 * (panel_width + 90.0),
            top: 40.0,
            width: panel_width,
            height: height - 100.0,
            x: (0.0, x_max),
            y: (0.0, y_max),
        };
        let mine: Vec<&ErrorTrace> = traces
            .iter()
            .filter(|t| t.contingency == contingency)
            .collect();
        let title = format!("({letter}) {contingency}, n = {}", mine.len());
        panel.axes(
            &mut svg,
            &ticks(0.0, x_max, 6),
            &ticks(0.0, y_max, 6),
            &|v| format!("{v}"),
            ("filter update", "localisation error (cm)", &title),
        );
        for (i, t) in mine.iter().enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            let pts: Vec<_> = t
                .map_error_m
                .iter()
                .enumerate()
                .filter(|(_, e)| e.is_finite())
                .map(|(u, e)| panel.at((u + 1) as f64, cm(*e)))
                .collect();
            svg.polyline("trial", &pts, &Style::stroke(colour, 1.2).opacity(0.85));
            let end = panel.at(t.map_error_m.len() as f64, cm(t.final_error_m));
            svg.cross("termination", end, 5.0, &Style::stroke("red", 2.0));
        }
    }
    svg.text(
        (0.5 * width, height - 10.0),
        12.0,
        Anchor::Middle,
        0.0,
        "lines: the MAP estimate's corner error after each filter update; red ×: the trial's final error, paddle tip to true corner",
    );
    svg.finish()
}

/// Reads the error traces of `trials` (the summaries
/// [`crate::experiment::run_experiment`] returned) in the experiment
/// directory `dir` and writes `dir/figure3.svg` and `dir/figure3.png`;
/// returns the number of trials drawn. A trace that is missing or not its
/// trial's is an error naming the file (see
/// [`crate::experiment::read_traces`]), not a trial silently left out.
pub fn write_experiment_figure(dir: &Path, trials: &[TrialSummary]) -> Result<usize, SimError> {
    let traces = read_traces(dir, trials)?;
    let svg = experiment_figure_svg(&traces);
    write_svg_png(
        &svg,
        &dir.join("figure3.svg"),
        Some(&dir.join("figure3.png")),
    )?;
    Ok(traces.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(contingency: Contingency, seed: u64, n: usize) -> ErrorTrace {
        ErrorTrace {
            contingency,
            seed,
            map_error_m: (0..n).map(|i| 0.1 / (1.0 + i as f64)).collect(),
            goal_probability: vec![0.0; n],
            final_error_m: 0.005,
        }
    }

    #[test]
    fn one_line_and_one_cross_per_trial() {
        let traces = [
            trace(Contingency::Easy, 0, 50),
            trace(Contingency::Easy, 1, 80),
            trace(Contingency::Hard, 0, 150),
        ];
        let svg = experiment_figure_svg(&traces);
        assert_eq!(svg.matches(r#"<polyline class="trial""#).count(), 3);
        assert_eq!(svg.matches(r#"<path class="termination""#).count(), 3);
        assert!(svg.contains("(c) easy, n = 2") && svg.contains("(d) hard, n = 1"));
        assert!(svg.contains("red ×: the trial's final error"));
    }

    #[test]
    fn no_traces_still_draws_both_panels() {
        let svg = experiment_figure_svg(&[]);
        assert_eq!(svg.matches(r#"class="frame""#).count(), 2);
        assert!(!svg.contains("NaN"));
    }
}
