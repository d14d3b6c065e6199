//! SVG figures drawn with plotters: learning curves (median line, quartile band per arm) and
//! per-arm bar charts with published anchors.
//!
//! Figures are rendered into a string and written atomically by the caller, so an interrupted
//! run never leaves half a figure.

pub mod demonstration;

use crate::format::number;
use crate::runner::{CurveBand, CurveSpec};
use anyhow::anyhow;
use plotters::prelude::*;

/// Colours for successive arms (colour-blind safe, Okabe and Ito).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

/// The colour of the `i`-th arm.
pub fn arm_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Draws one learning curve per arm: the median as a line, its 95% interval shaded (the p25-p75
/// band where a curve has no interval, as the studio's conditions). When the
/// arms settle at x values an order of magnitude or more apart, the x axis is logarithmic, so the
/// fast arms are not pressed against the y axis.
pub fn learning_curves(spec: &CurveSpec, arms: &[(String, &CurveBand)]) -> anyhow::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (860, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let finite = |v: &f64| v.is_finite();
        let x_max = spec.grid.iter().copied().filter(finite).fold(1.0, f64::max);
        let all_y = arms
            .iter()
            .flat_map(|(_, b)| b.p25.iter().chain(&b.p75).chain(&b.median).chain(&b.median_lo).chain(&b.median_hi))
            .copied()
            .filter(finite);
        let (y_min, y_max) = all_y.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let (y_min, y_max) = if y_min.is_finite() { pad(y_min, y_max) } else { (0.0, 1.0) };
        let mut builder = ChartBuilder::on(&root);
        builder.caption(&spec.title, ("sans-serif", 20)).margin(12).x_label_area_size(45).y_label_area_size(65);
        let x_low = spec.grid.iter().copied().filter(|x| x.is_finite() && *x > 0.0).fold(f64::INFINITY, f64::min);
        if wants_log_x(spec, arms) && x_low < x_max {
            let mut chart = builder.build_cartesian_2d((x_low..x_max).log_scale(), y_min..y_max).map_err(plot_error)?;
            chart
                .configure_mesh()
                .x_desc(format!("{} (log scale)", spec.x_label))
                .x_labels(8)
                .y_desc(&spec.y_label)
                .x_label_formatter(&|x| number(*x))
                .y_label_formatter(&|y| number(*y))
                .draw()
                .map_err(plot_error)?;
            draw_bands(&mut chart, spec, arms, x_low)?;
        } else {
            let mut chart = builder.build_cartesian_2d(0.0..x_max, y_min..y_max).map_err(plot_error)?;
            chart
                .configure_mesh()
                .x_desc(&spec.x_label)
                .y_desc(&spec.y_label)
                .x_label_formatter(&|x| number(*x))
                .y_label_formatter(&|y| number(*y))
                .draw()
                .map_err(plot_error)?;
            draw_bands(&mut chart, spec, arms, f64::NEG_INFINITY)?;
        }
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// The first x at which a median curve is within a tenth of its whole change of its final value,
/// or `None` for a curve that does not change.
fn settling_x(grid: &[f64], median: &[f64]) -> Option<f64> {
    let points: Vec<(f64, f64)> =
        grid.iter().zip(median).filter(|(x, y)| x.is_finite() && y.is_finite()).map(|(x, y)| (*x, *y)).collect();
    let (first, last) = (points.first()?.1, points.last()?.1);
    let change = (last - first).abs();
    if change < 1e-12 {
        return None;
    }
    points.iter().find(|(_, y)| (y - last).abs() <= 0.1 * change).map(|(x, _)| *x)
}

/// Whether the arms settle an order of magnitude or more apart on the x axis.
fn wants_log_x(spec: &CurveSpec, arms: &[(String, &CurveBand)]) -> bool {
    let low = spec.grid.iter().copied().filter(|x| x.is_finite() && *x > 0.0).fold(f64::INFINITY, f64::min);
    let settled: Vec<f64> =
        arms.iter().filter_map(|(_, b)| settling_x(&spec.grid, &b.median)).map(|x| x.max(low)).collect();
    let (lo, hi) = settled.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    settled.len() >= 2 && lo.is_finite() && hi / lo >= 10.0
}

/// Draws each arm's band and median line, leaving out points left of `x_low` (zero on a log axis).
fn draw_bands<'a, X>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, Cartesian2d<X, plotters::coord::types::RangedCoordf64>>,
    spec: &CurveSpec,
    arms: &[(String, &CurveBand)],
    x_low: f64,
) -> anyhow::Result<()>
where
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    for (i, (name, band)) in arms.iter().enumerate() {
        let colour = arm_colour(i);
        let points = |values: &[f64]| -> Vec<(f64, f64)> {
            spec.grid
                .iter()
                .zip(values)
                .filter(|(x, y)| x.is_finite() && y.is_finite() && **x >= x_low)
                .map(|(x, y)| (*x, *y))
                .collect()
        };
        let with_interval = band.median_lo.len() == band.median.len() && !band.median.is_empty();
        let (top, bottom) = if with_interval { (&band.median_hi, &band.median_lo) } else { (&band.p75, &band.p25) };
        let mut outline = points(top);
        let mut lower = points(bottom);
        lower.reverse();
        outline.extend(lower);
        if outline.len() >= 3 {
            chart.draw_series(std::iter::once(Polygon::new(outline, colour.mix(0.18)))).map_err(plot_error)?;
        }
        // Past the palette's eight colours the lines are dashed, so no two arms look alike.
        if i < PALETTE.len() {
            chart
                .draw_series(LineSeries::new(points(&band.median), colour.stroke_width(2)))
                .map_err(plot_error)?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        } else {
            chart
                .draw_series(DashedLineSeries::new(points(&band.median), 8, 5, colour.stroke_width(2)))
                .map_err(plot_error)?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    plotters::element::DashedPathElement::new(vec![(x, y), (x + 20, y)], 5, 3, colour.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(plot_error)?;
    Ok(())
}

/// One bar of [`bars_with_anchors`].
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    /// The arm's name.
    pub name: String,
    /// Median over seeds.
    pub median: f64,
    /// 25th percentile.
    pub p25: f64,
    /// 75th percentile.
    pub p75: f64,
    /// A published figure to mark beside it.
    pub anchor: Option<f64>,
    /// Whether the median is only a lower bound (seeds capped by their budget): drawn hollow.
    pub lower_bound: bool,
}

/// One bar per arm at its median with a p25-p75 whisker, on a log y axis, and a black triangle
/// where a published figure exists. A bar whose median is a lower bound is drawn hollow, with
/// an arrow up from its top.
pub fn bars_with_anchors(title: &str, y_label: &str, bars: &[Bar]) -> anyhow::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (860, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let values = bars.iter().flat_map(|b| [b.median, b.p25, b.p75, b.anchor.unwrap_or(b.median)]);
        let positive: Vec<f64> = values.filter(|v| v.is_finite() && *v > 0.0).collect();
        let y_max = positive.iter().copied().fold(10.0, f64::max) * 2.0;
        let y_min = positive.iter().copied().fold(y_max, f64::min) / 2.0;
        let n = bars.len();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), (y_min..y_max).log_scale())
            .map_err(plot_error)?;
        let names: Vec<String> = bars.iter().map(|b| b.name.clone()).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_desc(y_label)
            .y_label_formatter(&|y| number(*y))
            .draw()
            .map_err(plot_error)?;
        for (i, bar) in bars.iter().enumerate() {
            let x = i as f64;
            let colour = arm_colour(i);
            let corners = [(x - 0.3, y_min), (x + 0.3, bar.median)];
            let style = if bar.lower_bound { colour.stroke_width(2) } else { colour.filled() };
            chart.draw_series(std::iter::once(Rectangle::new(corners, style))).map_err(plot_error)?;
            if bar.lower_bound {
                draw_up_arrow(&mut chart, x, bar.median, colour)?;
            }
            chart
                .draw_series(std::iter::once(PathElement::new(vec![(x, bar.p25), (x, bar.p75)], BLACK.stroke_width(2))))
                .map_err(plot_error)?;
            if let Some(anchor) = bar.anchor {
                chart
                    .draw_series(std::iter::once(TriangleMarker::new((x, anchor), 7, BLACK.filled())))
                    .map_err(plot_error)?;
            }
        }
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// One point of a scaling figure: an x value and the distribution of the metric there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalingPoint {
    /// Position on the x axis.
    pub x: f64,
    /// Median over seeds.
    pub median: f64,
    /// 25th percentile.
    pub p25: f64,
    /// 75th percentile.
    pub p75: f64,
    /// Whether the median is only a lower bound (seeds capped by their budget): drawn as a
    /// hollow marker with an arrow up.
    pub lower_bound: bool,
}

/// Draws a short arrow pointing up from `(x, y)` on a log y axis: "at least this much".
fn draw_up_arrow<'a, X, Y>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, Cartesian2d<X, Y>>,
    x: f64,
    y: f64,
    colour: RGBColor,
) -> anyhow::Result<()>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let top = y * 1.8;
    chart
        .draw_series(std::iter::once(PathElement::new(vec![(x, y), (x, top)], colour.stroke_width(2))))
        .map_err(plot_error)?;
    chart.draw_series(std::iter::once(TriangleMarker::new((x, top), 5, colour.filled()))).map_err(plot_error)?;
    Ok(())
}

/// One line per group through `(x, median)` points with p25-p75 whiskers, on a log y axis
/// (scaling experiments: steps or traces against the lock's n, the taxi's size, the noise p).
pub fn scaling_lines(
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[(String, Vec<ScalingPoint>)],
) -> anyhow::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (860, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let points = || groups.iter().flat_map(|(_, p)| p.iter());
        let x_min = points().map(|p| p.x).fold(f64::INFINITY, f64::min);
        let x_max = points().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
        let (x_min, x_max) = if x_min.is_finite() { pad(x_min, x_max) } else { (0.0, 1.0) };
        let positive: Vec<f64> =
            points().flat_map(|p| [p.median, p.p25, p.p75]).filter(|v| v.is_finite() && *v > 0.0).collect();
        let y_max = positive.iter().copied().fold(1.0, f64::max) * 2.0;
        let y_min = positive.iter().copied().fold(y_max, f64::min) / 2.0;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(x_min..x_max, (y_min..y_max).log_scale())
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_label_formatter(&|x| number(*x))
            .y_label_formatter(&|y| number(*y))
            .draw()
            .map_err(plot_error)?;
        for (i, (name, group)) in groups.iter().enumerate() {
            let colour = arm_colour(i);
            let line: Vec<(f64, f64)> = group.iter().filter(|p| p.median > 0.0).map(|p| (p.x, p.median)).collect();
            chart
                .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
                .map_err(plot_error)?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            for p in group.iter().filter(|p| p.median > 0.0) {
                let style = if p.lower_bound { colour.stroke_width(2) } else { colour.filled() };
                chart.draw_series(std::iter::once(Circle::new((p.x, p.median), 4, style))).map_err(plot_error)?;
                if p.lower_bound {
                    draw_up_arrow(&mut chart, p.x, p.median, colour)?;
                }
            }
            for &ScalingPoint { x, p25, p75, .. } in group {
                if p25 > 0.0 && p75 > 0.0 {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(x, p25), (x, p75)],
                            colour.stroke_width(1),
                        )))
                        .map_err(plot_error)?;
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// Widens `[lo, hi]` by 5% on each side (or by 1 when it is a single value).
pub(crate) fn pad(lo: f64, hi: f64) -> (f64, f64) {
    if (hi - lo).abs() < 1e-12 {
        return (lo - 1.0, hi + 1.0);
    }
    let margin = 0.05 * (hi - lo);
    (lo - margin, hi + margin)
}

/// Turns a plotters error into an anyhow error.
pub(crate) fn plot_error<E: std::fmt::Debug>(error: E) -> anyhow::Error {
    anyhow!("cannot draw the figure: {error:?}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_svg_names_every_arm_and_has_a_band() {
        let spec = CurveSpec {
            name: "c".into(),
            title: "Learning".into(),
            x_label: "steps".into(),
            y_label: "fraction".into(),
            grid: vec![1.0, 10.0, 100.0],
        };
        let band = CurveBand {
            median: vec![0.1, 0.5, 1.0],
            median_lo: vec![0.05, 0.45, 0.95],
            median_hi: vec![0.15, 0.55, 1.0],
            p25: vec![0.0, 0.4, 0.9],
            p75: vec![0.2, 0.6, 1.0],
        };
        let svg = learning_curves(&spec, &[("alpha".into(), &band), ("beta".into(), &band)]).unwrap();
        assert!(svg.contains("<svg"));
        assert!(svg.contains("alpha") && svg.contains("beta") && svg.contains("Learning"));
        assert!(svg.contains("<polygon"), "no band drawn");
    }

    #[test]
    fn arms_settling_orders_of_magnitude_apart_get_a_log_step_axis() {
        let grid: Vec<f64> = (0..=100).map(|i| f64::from(i) * 1000.0).collect();
        let spec = CurveSpec {
            name: "c".into(),
            title: "Learning".into(),
            x_label: "agent steps".into(),
            y_label: "fraction".into(),
            grid: grid.clone(),
        };
        // Settles at the first positive step (1,000) against 60,000: a log axis.
        let step_at = |at: f64| -> Vec<f64> { grid.iter().map(|&x| if x >= at { 1.0 } else { 0.0 }).collect() };
        let band = |median: Vec<f64>| CurveBand {
            p25: median.clone(),
            p75: median.clone(),
            median_lo: median.clone(),
            median_hi: median.clone(),
            median,
        };
        let (fast, slow, middling) = (band(step_at(500.0)), band(step_at(60_000.0)), band(step_at(20_000.0)));
        let far = learning_curves(&spec, &[("fast".into(), &fast), ("slow".into(), &slow)]).unwrap();
        assert!(far.contains("agent steps (log scale)"), "arms 60x apart need a log axis");
        let near = learning_curves(&spec, &[("middling".into(), &middling), ("slow".into(), &slow)]).unwrap();
        assert!(!near.contains("log scale"), "arms 3x apart keep the linear axis");
        assert!(near.contains("<polygon") && far.contains("<polygon"), "every figure keeps its quartile band");
    }

    #[test]
    fn arms_past_the_palette_are_dashed() {
        let spec = CurveSpec {
            name: "c".into(),
            title: "Many".into(),
            x_label: "steps".into(),
            y_label: "fraction".into(),
            grid: (0..50).map(f64::from).collect(),
        };
        let band = CurveBand {
            median: vec![0.5; 50],
            median_lo: Vec::new(),
            median_hi: Vec::new(),
            p25: vec![0.4; 50],
            p75: vec![0.6; 50],
        };
        let names: Vec<String> = (0..=PALETTE.len()).map(|i| format!("arm {i}")).collect();
        let lines = |n: usize| {
            let arms: Vec<(String, &CurveBand)> = names[..n].iter().map(|a| (a.clone(), &band)).collect();
            learning_curves(&spec, &arms).unwrap().matches("<polyline").count()
        };
        let (solid, one_more) = (lines(PALETTE.len()), lines(PALETTE.len() + 1));
        // A solid arm adds its line and its legend mark; a dashed one many short dashes.
        assert!(one_more > solid + 10, "{solid} polylines with 8 arms, {one_more} with 9");
    }

    fn point(x: f64, median: f64, p25: f64, p75: f64) -> ScalingPoint {
        ScalingPoint { x, median, p25, p75, lower_bound: false }
    }

    #[test]
    fn scaling_svg_has_a_line_and_point_per_group() {
        let groups = vec![
            ("auto".to_string(), vec![point(2.0, 10.0, 8.0, 12.0), point(4.0, 100.0, 90.0, 110.0)]),
            ("mbp".to_string(), vec![point(2.0, 2.0, 2.0, 2.0), point(4.0, 4.0, 3.0, 4.0)]),
        ];
        let svg = scaling_lines("Scaling", "n", "steps", &groups).unwrap();
        assert!(svg.contains("auto") && svg.contains("mbp"));
        assert_eq!(svg.matches("<circle").count(), 4);
        assert_eq!(hollow_circles(&svg), 0, "no capped point, no hollow marker");
    }

    /// SVG elements of `tag` drawn without a fill.
    fn hollow(svg: &str, tag: &str) -> usize {
        svg.split(tag).skip(1).filter(|c| c.split('>').next().unwrap_or("").contains("fill=\"none\"")).count()
    }

    fn hollow_circles(svg: &str) -> usize {
        hollow(svg, "<circle")
    }

    #[test]
    fn capped_points_and_bars_are_hollow_with_an_arrow() {
        let mut capped = point(4.0, 100.0, 100.0, 100.0);
        capped.lower_bound = true;
        let groups = vec![("auto".to_string(), vec![point(2.0, 10.0, 8.0, 12.0), capped])];
        let svg = scaling_lines("Scaling", "n", "steps", &groups).unwrap();
        assert_eq!(svg.matches("<circle").count(), 2);
        assert_eq!(svg.matches("<circle").filter(|_| true).count(), 2);
        let hollow = svg
            .split("<circle")
            .skip(1)
            .filter(|c| c.split('>').next().unwrap_or("").contains("fill=\"none\""))
            .count();
        assert_eq!(hollow, 1, "the capped point is hollow, the measured one filled");
        let bar =
            |lower_bound| Bar { name: "a".into(), median: 100.0, p25: 90.0, p75: 100.0, anchor: None, lower_bound };
        let hollow_rects = |svg: &str| {
            svg.split("<rect").skip(1).filter(|c| c.split('>').next().unwrap_or("").contains("fill=\"none\"")).count()
        };
        let measured = bars_with_anchors("Steps", "steps", &[bar(false)]).unwrap();
        let lower = bars_with_anchors("Steps", "steps", &[bar(true)]).unwrap();
        assert_eq!(hollow_rects(&lower), hollow_rects(&measured) + 1, "a capped bar is drawn hollow");
        assert!(lower.matches("<polygon").count() > measured.matches("<polygon").count(), "and gets an arrow head");
    }

    #[test]
    fn bars_svg_draws_anchor_markers() {
        let bar = |name: &str, median: f64, anchor| Bar {
            name: name.into(),
            median,
            p25: 0.8 * median,
            p75: 1.2 * median,
            anchor,
            lower_bound: false,
        };
        let svg = bars_with_anchors("Steps", "steps", &[bar("a", 100.0, Some(50.0)), bar("b", 1000.0, None)]).unwrap();
        assert!(svg.contains("Steps"));
        assert!(svg.matches("<polygon").count() >= 1, "anchor triangle missing");
    }
}
