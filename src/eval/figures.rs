//! SVG figures like the paper's Fig. 7 (bars with std and significance asterisks) and Fig. 8 (orientation
//! tracking, mean +- std over repetitions vs the reference). Drawn with plotters' SVG backend; text is
//! emitted as SVG `<text>` elements (plotters' built-in naive font metrics, no system fonts needed).
//!
//! Both figures are sized for one column of a two-column paper: `width="3.5in"` with a viewBox
//! [`FIG_WIDTH`] units wide, so one unit is 0.5 pt and the smallest text, [`MIN_FONT`] units, is 7 pt at
//! that width. Metric names carry a real subscript (`e<tspan dy="4" font-size="14">pos</tspan>`).

use super::metrics::sample_previous;
use super::stats::summarize;
use super::table::{cases, Evaluation, Metric, RunRecord};
use crate::error::{Error, Result};
use plotters::prelude::*;

const BASELINE: RGBColor = RGBColor(230, 120, 30);
const EXPLORATION: RGBColor = RGBColor(40, 100, 200);

fn color(method: &str) -> RGBColor {
    if method == "baseline" {
        BASELINE
    } else {
        EXPLORATION
    }
}

/// Width of both figures' viewBox (user units); the SVG's width is 3.5 in, so a unit is 0.5 pt.
pub const FIG_WIDTH: u32 = 504;
/// Height of both figures' viewBox (user units): 4.25 in at 3.5 in width.
pub const FIG_HEIGHT: u32 = 612;
/// Physical width of both figures (inches).
pub const FIG_WIDTH_IN: f64 = 3.5;
/// Smallest font size in the figures (user units): 7 pt at [`FIG_WIDTH_IN`].
pub const MIN_FONT: u32 = 14;
/// Font of the axis descriptions and the title (user units, 8 pt).
const LABEL_FONT: u32 = 16;
/// How far a subscript sits below the baseline (user units).
const SUB_SHIFT: u32 = 4;
/// Font of Fig. 7's significance asterisks (user units).
const STAR_FONT: u32 = 24;

/// The smallest whole plotters font size that plotters' SVG backend writes as at least `font-size="units"`
/// (it divides by 1.24, and its chart labels take whole sizes): 14 -> 18 (14.5), 16 -> 20 (16.1).
fn font(units: u32) -> f64 {
    (f64::from(units) * 1.24).ceil()
}

/// Sets the SVG's physical size (3.5 in wide, the viewBox kept) and writes the metric names with a real
/// subscript: `e_pos` as `e` + `pos` shifted below the baseline (`<tspan dy>`, which every SVG renderer
/// draws) at [`MIN_FONT`].
fn finish_svg(svg: String) -> String {
    let size = format!("width=\"{FIG_WIDTH}\" height=\"{FIG_HEIGHT}\"");
    let inches = format!(
        "width=\"{FIG_WIDTH_IN}in\" height=\"{}in\"",
        FIG_WIDTH_IN * f64::from(FIG_HEIGHT) / f64::from(FIG_WIDTH)
    );
    let mut out = svg.replacen(&size, &inches, 1);
    for name in ["pos", "rot"] {
        let plain = format!("e_{name}");
        let mut done = String::with_capacity(out.len());
        let mut rest = out.as_str();
        while let Some(at) = rest.find(&plain) {
            // the subscript, then the rest of the text element shifted back to the baseline
            let after = &rest[at + plain.len()..];
            let end = after.find("</text>").unwrap_or(after.len());
            done.push_str(&rest[..at]);
            done.push_str(&format!(
                "e<tspan dy=\"{SUB_SHIFT}\" font-size=\"{MIN_FONT}\">{name}</tspan><tspan dy=\"-{SUB_SHIFT}\">{}</tspan>",
                &after[..end]
            ));
            rest = &after[end..];
        }
        done.push_str(rest);
        out = done;
    }
    out
}

/// Why Fig. 7 would be empty (no successful run of any case has a value), or `None` when it has bars.
pub fn fig7_empty(ev: &Evaluation) -> Option<String> {
    let any = cases(&ev.groups).iter().any(|(o, t)| {
        ["baseline", "exploration"].iter().any(|me| {
            ev.group(o, t, me)
                .is_some_and(|g| Metric::ALL.iter().any(|&m| g.summary(m).mean.is_some()))
        })
    });
    (!any).then(|| "fig7.svg not drawn: no successful run to show".to_string())
}

/// Why Fig. 8 of `object` / `task` would be empty (no successful run of the case with orientation data),
/// or `None` when it has curves.
pub fn fig8_empty(ev: &Evaluation, object: &str, task: &str) -> Option<String> {
    let any = ev.runs.iter().any(|r| {
        r.label.object == object
            && r.label.task == task
            && !r.label.failed
            && r.orientation.as_ref().is_some_and(|o| !o.t.is_empty())
    });
    (!any).then(|| {
        format!("fig8.svg not drawn: no successful run of {object} / {task} with orientation data")
    })
}

fn plot_err<E: std::fmt::Display>(what: &str) -> impl FnOnce(E) -> Error + '_ {
    move |e| Error::failed(format!("drawing {what}: {e}"))
}

/// Fig. 7: one row per metric (contact loss %, e_rot deg, e_pos cm), per object x task case a baseline and
/// an exploration bar (mean over successful runs) with a std line where the group has two runs or more;
/// `*` above the pair where p < .05. Each case is labelled with its object and, below, its task.
pub fn fig7_svg(ev: &Evaluation) -> Result<String> {
    let cases = cases(&ev.groups);
    let n = cases.len().max(1);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (FIG_WIDTH, FIG_HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err("fig7"))?;
        let rows = root.split_evenly((3, 1));
        for (row, (area, m)) in rows.iter().zip(Metric::ALL).enumerate() {
            let k = m.human_scale();
            let bar = |object: &str, task: &str, method: &str| {
                ev.group(object, task, method).map(|g| {
                    let s = g.summary(m);
                    let std = if s.n >= 2 { s.std.map(|v| v * k) } else { None };
                    (s.mean.map(|v| v * k), std)
                })
            };
            let mut ymax: f64 = 0.0;
            for (o, t) in &cases {
                for me in ["baseline", "exploration"] {
                    if let Some((Some(mean), std)) = bar(o, t, me) {
                        ymax = ymax.max(mean + std.unwrap_or(0.0));
                    }
                }
            }
            // headroom for the asterisks and (first row) the legend
            let headroom = if row == 0 { 2.0 } else { 1.45 };
            let ymax = if ymax > 0.0 { ymax * headroom } else { 1.0 };
            let mut chart = ChartBuilder::on(area)
                .margin(6)
                .x_label_area_size(36)
                .y_label_area_size(70)
                .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0f64..ymax)
                .map_err(plot_err("fig7"))?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .y_max_light_lines(1)
                .x_labels(0)
                .x_label_style(("sans-serif", font(MIN_FONT)))
                .y_label_style(("sans-serif", font(MIN_FONT)))
                .axis_desc_style(("sans-serif", font(LABEL_FONT)))
                .y_desc(match m {
                    Metric::ContactLoss => "contact loss [%]".to_string(),
                    _ => format!("{} [{}]", m.key(), m.human_unit()),
                })
                .draw()
                .map_err(plot_err("fig7"))?;
            // case labels: the object, and below it the task
            let centre = plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            );
            let style = ("sans-serif", font(MIN_FONT))
                .into_font()
                .color(&BLACK)
                .pos(centre);
            for (i, (o, t)) in cases.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(i as f64, 0.0));
                for (line, text) in [o, t].into_iter().enumerate() {
                    root.draw(&Text::new(
                        text.clone(),
                        (px, py + 4 + line as i32 * (MIN_FONT as i32 + 2)),
                        style.clone(),
                    ))
                    .map_err(plot_err("fig7"))?;
                }
            }
            for (mi, me) in ["baseline", "exploration"].into_iter().enumerate() {
                let off = if mi == 0 { -0.19 } else { 0.19 };
                let c = color(me);
                let bars: Vec<(f64, f64, Option<f64>)> = cases
                    .iter()
                    .enumerate()
                    .filter_map(|(i, (o, t))| match bar(o, t, me) {
                        Some((Some(mean), std)) => Some((i as f64 + off, mean, std)),
                        _ => None,
                    })
                    .collect();
                chart
                    .draw_series(bars.iter().map(|&(x, mean, _)| {
                        Rectangle::new([(x - 0.16, 0.0), (x + 0.16, mean)], c.filled())
                    }))
                    .map_err(plot_err("fig7"))?
                    .label(me)
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled())
                    });
                // error bars only where the std exists (n >= 2)
                chart
                    .draw_series(
                        bars.iter()
                            .filter_map(|&(x, mean, std)| Some((x, mean, std?)))
                            .flat_map(|(x, mean, std)| {
                                let lo = (mean - std).max(0.0);
                                let hi = mean + std;
                                [
                                    PathElement::new(vec![(x, lo), (x, hi)], BLACK.stroke_width(2)),
                                    PathElement::new(
                                        vec![(x - 0.06, hi), (x + 0.06, hi)],
                                        BLACK.stroke_width(2),
                                    ),
                                    PathElement::new(
                                        vec![(x - 0.06, lo), (x + 0.06, lo)],
                                        BLACK.stroke_width(2),
                                    ),
                                ]
                            }),
                    )
                    .map_err(plot_err("fig7"))?;
            }
            let stars: Vec<(f64, f64)> = cases
                .iter()
                .enumerate()
                .filter(|(_, (o, t))| {
                    ev.comparison(o, t, m)
                        .and_then(|c| c.welch)
                        .is_some_and(|w| w.significant())
                })
                .map(|(i, (o, t))| {
                    let top = ["baseline", "exploration"]
                        .iter()
                        .filter_map(|me| {
                            bar(o, t, me).and_then(|(mean, std)| Some(mean? + std.unwrap_or(0.0)))
                        })
                        .fold(0.0, f64::max);
                    (i as f64, top + ymax * 0.04)
                })
                .collect();
            chart
                .draw_series(stars.iter().map(|&(x, y)| {
                    Text::new(
                        "*",
                        (x, y),
                        ("sans-serif", font(STAR_FONT))
                            .into_font()
                            .color(&BLACK)
                            .pos(plotters::style::text_anchor::Pos::new(
                                plotters::style::text_anchor::HPos::Center,
                                plotters::style::text_anchor::VPos::Center,
                            )),
                    )
                }))
                .map_err(plot_err("fig7"))?;
            if row > 0 {
                continue;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font(("sans-serif", font(MIN_FONT)))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(plot_err("fig7"))?;
        }
        root.present().map_err(plot_err("fig7"))?;
    }
    Ok(finish_svg(buf))
}

/// Mean and std over runs of one orientation component on a time grid.
struct Band {
    mean: Vec<f64>,
    std: Vec<f64>,
}

fn band(grid: &[f64], runs: &[&RunRecord], axis: usize, desired: bool) -> Band {
    let per_run: Vec<Vec<f64>> = runs
        .iter()
        .filter_map(|r| r.orientation.as_ref())
        .map(|o| {
            let src = if desired { &o.desired } else { &o.actual };
            sample_previous(grid, &o.t)
                .into_iter()
                .map(|k| src[k][axis].to_degrees())
                .collect()
        })
        .collect();
    let (mut mean, mut std) = (Vec::new(), Vec::new());
    for j in 0..grid.len() {
        let col: Vec<f64> = per_run.iter().map(|v| v[j]).collect();
        let s = summarize(&col);
        mean.push(s.mean.unwrap_or(0.0));
        std.push(s.std.unwrap_or(0.0));
    }
    Band { mean, std }
}

/// The (object, task) case Fig. 8 shows: the requested one, else the first object (sorted) on its second
/// task (the paper shows task 2 on object 1), else its first task.
pub fn fig8_case(
    ev: &Evaluation,
    object: Option<&str>,
    task: Option<&str>,
) -> Option<(String, String)> {
    let cases = cases(&ev.groups);
    let object = object
        .map(str::to_string)
        .or_else(|| cases.first().map(|c| c.0.clone()))?;
    let tasks: Vec<&String> = cases
        .iter()
        .filter(|c| c.0 == object)
        .map(|c| &c.1)
        .collect();
    let task = match task {
        Some(t) => t.to_string(),
        None => (*tasks.get(1).or(tasks.first())?).clone(),
    };
    Some((object, task))
}

/// Fig. 8: orientation tracking of one object x task case. One row per palm axis (rotation about x, y, z in
/// deg, relative to each run's first desired orientation); per method the mean over successful runs as a
/// solid line with a +- std band, and the reference (mean desired) dashed.
pub fn fig8_svg(ev: &Evaluation, object: &str, task: &str) -> Result<String> {
    let runs_of = |me: &str| -> Vec<&RunRecord> {
        ev.runs
            .iter()
            .filter(|r| {
                r.label.object == object
                    && r.label.task == task
                    && r.label.method == me
                    && !r.label.failed
                    && r.orientation.is_some()
            })
            .collect()
    };
    let methods: Vec<(&str, Vec<&RunRecord>)> = ["baseline", "exploration"]
        .into_iter()
        .map(|me| (me, runs_of(me)))
        .filter(|(_, r)| !r.is_empty())
        .collect();
    let all: Vec<&RunRecord> = methods
        .iter()
        .flat_map(|(_, r)| r.iter().copied())
        .collect();
    let t_end = all
        .iter()
        .filter_map(|r| r.orientation.as_ref().and_then(|o| o.t.last().copied()))
        .fold(f64::INFINITY, f64::min);
    let t_end = if t_end.is_finite() && t_end > 0.0 {
        t_end
    } else {
        1.0
    };
    let steps = 400usize;
    let grid: Vec<f64> = (0..=steps)
        .map(|i| t_end * i as f64 / steps as f64)
        .collect();
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (FIG_WIDTH, FIG_HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err("fig8"))?;
        let root = root
            .titled(
                &format!("orientation tracking: {object} / {task}"),
                ("sans-serif", font(LABEL_FONT)),
            )
            .map_err(plot_err("fig8"))?;
        let rows = root.split_evenly((3, 1));
        for (axis, area) in rows.iter().enumerate() {
            let name = ["x", "y", "z"][axis];
            let reference = band(&grid, &all, axis, true);
            let bands: Vec<(&str, Band)> = methods
                .iter()
                .map(|(me, r)| (*me, band(&grid, r, axis, false)))
                .collect();
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for b in bands.iter().map(|(_, b)| b).chain([&reference]) {
                for (m, s) in b.mean.iter().zip(&b.std) {
                    lo = lo.min(m - s);
                    hi = hi.max(m + s);
                }
            }
            if !lo.is_finite() || !hi.is_finite() {
                (lo, hi) = (-1.0, 1.0);
            }
            let pad = ((hi - lo) * 0.1).max(0.5);
            let mut chart = ChartBuilder::on(area)
                .margin(6)
                .x_label_area_size(46)
                .y_label_area_size(70)
                .build_cartesian_2d(0f64..t_end, (lo - pad)..(hi + pad))
                .map_err(plot_err("fig8"))?;
            chart
                .configure_mesh()
                .max_light_lines(1)
                .x_labels(6)
                .y_labels(5)
                .x_label_style(("sans-serif", font(MIN_FONT)))
                .y_label_style(("sans-serif", font(MIN_FONT)))
                .axis_desc_style(("sans-serif", font(LABEL_FONT)))
                .x_desc("time [s]")
                .y_desc(format!("rot. about {name} [deg]"))
                .draw()
                .map_err(plot_err("fig8"))?;
            for (me, b) in &bands {
                let c = color(me);
                let n_runs = methods.iter().find(|m| m.0 == *me).map_or(0, |m| m.1.len());
                let mut poly: Vec<(f64, f64)> = grid
                    .iter()
                    .zip(b.mean.iter().zip(&b.std))
                    .map(|(&t, (m, s))| (t, m + s))
                    .collect();
                poly.extend(
                    grid.iter()
                        .zip(b.mean.iter().zip(&b.std))
                        .rev()
                        .map(|(&t, (m, s))| (t, m - s)),
                );
                // the +- std band only where there is a std (n >= 2)
                if n_runs >= 2 {
                    chart
                        .draw_series([Polygon::new(poly, c.mix(0.2).filled())])
                        .map_err(plot_err("fig8"))?;
                }
                chart
                    .draw_series(LineSeries::new(
                        grid.iter().copied().zip(b.mean.iter().copied()),
                        c.stroke_width(2),
                    ))
                    .map_err(plot_err("fig8"))?
                    .label(format!("{me} (n={n_runs})"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                    });
            }
            chart
                .draw_series(DashedLineSeries::new(
                    grid.iter().copied().zip(reference.mean.iter().copied()),
                    8,
                    5,
                    BLACK.stroke_width(2),
                ))
                .map_err(plot_err("fig8"))?
                .label("reference")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(2))
                });
            if axis > 0 {
                continue;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .label_font(("sans-serif", font(MIN_FONT)))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(plot_err("fig8"))?;
        }
        root.present().map_err(plot_err("fig8"))?;
    }
    Ok(finish_svg(buf))
}
