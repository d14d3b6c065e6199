//! Figures of the demonstration study (thesis figures 2.10 to 2.20): demonstrated paths dashed,
//! reproductions in red, objects as +, walls as bars; and per object frame, the GMM components
//! as 2 sd ellipses with the GMR mean and its 2 sd band, one panel per coordinate against time;
//! and for `rotated-objects`, success (and the constraint errors behind it) against the angle
//! the objects were turned by.

use super::{arm_colour, pad, plot_error, ScalingPoint};
use crate::format::number;
use help_lfd::experiments::FramePlot;
use plotters::prelude::*;

/// What a trajectory figure shows.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// Demonstrated paths (grey, dashed).
    pub demonstrations: Vec<Vec<(f64, f64)>>,
    /// Reproduced paths (red).
    pub reproductions: Vec<Vec<(f64, f64)>>,
    /// Labelled object positions (+).
    pub objects: Vec<(String, (f64, f64))>,
    /// Tops of walls standing on y = 0 (drawn as bars).
    pub walls: Vec<(f64, f64)>,
    /// The task model's object frames, for the mixture figures.
    pub frames: Vec<FramePlot>,
}

/// Draws a 2D scene.
pub fn trajectories(title: &str, scene: &Scene) -> anyhow::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (700, 620)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let all = scene
            .demonstrations
            .iter()
            .chain(&scene.reproductions)
            .flatten()
            .copied()
            .chain(scene.objects.iter().map(|o| o.1))
            .chain(scene.walls.iter().flat_map(|&(x, y)| [(x, 0.0), (x, y)]));
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in all {
            if x.is_finite() && y.is_finite() {
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let (x0, x1) = pad(x0, x1);
        let (y0, y1) = pad(y0, y1);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_label_formatter(&|x| number(*x))
            .y_label_formatter(&|y| number(*y))
            .draw()
            .map_err(plot_error)?;
        let grey = RGBColor(120, 120, 120);
        for (i, path) in scene.demonstrations.iter().enumerate() {
            let series = chart
                .draw_series(DashedLineSeries::new(path.iter().copied(), 6, 4, grey.stroke_width(1)))
                .map_err(plot_error)?;
            if i == 0 {
                series.label("demonstration").legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
            }
        }
        for &(x, top) in &scene.walls {
            chart
                .draw_series(std::iter::once(Rectangle::new([(x - 0.6, 0.0), (x + 0.6, top)], BLACK.mix(0.6).filled())))
                .map_err(plot_error)?;
        }
        for (i, path) in scene.reproductions.iter().enumerate() {
            let series =
                chart.draw_series(LineSeries::new(path.iter().copied(), RED.stroke_width(2))).map_err(plot_error)?;
            if i == 0 {
                series
                    .label("reproduction")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
            }
        }
        for (label, (x, y)) in &scene.objects {
            chart.draw_series(std::iter::once(Cross::new((*x, *y), 7, BLUE.stroke_width(2)))).map_err(plot_error)?;
            chart
                .draw_series(std::iter::once(Text::new(label.clone(), (*x, *y), ("sans-serif", 13).into_font())))
                .map_err(plot_error)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// Points on the 2 sd ellipse of a 2x2 covariance `[[a, b], [b, d]]` around `centre`.
pub fn ellipse(centre: (f64, f64), a: f64, b: f64, d: f64) -> Vec<(f64, f64)> {
    // Eigen-decomposition of a symmetric 2x2 matrix in closed form.
    let half_trace = 0.5 * (a + d);
    let root = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (l1, l2) = ((half_trace + root).max(0.0), (half_trace - root).max(0.0));
    let angle = if b.abs() < 1e-15 && a >= d {
        0.0
    } else if b.abs() < 1e-15 {
        std::f64::consts::FRAC_PI_2
    } else {
        (l1 - a).atan2(b)
    };
    let (c, s) = (angle.cos(), angle.sin());
    (0..=64)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 64.0;
            let (u, v) = (2.0 * l1.sqrt() * t.cos(), 2.0 * l2.sqrt() * t.sin());
            (centre.0 + c * u - s * v, centre.1 + s * u + c * v)
        })
        .collect()
}

/// One panel per constraint coordinate against normalised time: component ellipses (on
/// (t, c_i)), the GMR mean and its 2 sd band.
pub fn mixture(title: &str, frame: &FramePlot) -> anyhow::Result<String> {
    let n_coordinates = frame.means.first().map_or(0, |m| m.len().saturating_sub(1));
    let mut svg = String::new();
    {
        let height = 300 * n_coordinates.max(1) as u32 + 40;
        let root = SVGBackend::with_string(&mut svg, (760, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(plot_error)?;
        let panels = root.split_evenly((n_coordinates.max(1), 1));
        for (i, panel) in panels.iter().enumerate().take(n_coordinates) {
            let dim = i + 1;
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            for (k, mean) in frame.means.iter().enumerate() {
                let sd = frame.covariances[k][dim][dim].max(0.0).sqrt();
                lo = lo.min(mean[dim] - 2.0 * sd);
                hi = hi.max(mean[dim] + 2.0 * sd);
            }
            for (m, s) in frame.regression_mean.iter().zip(&frame.regression_sd) {
                lo = lo.min(m[i] - 2.0 * s[i]);
                hi = hi.max(m[i] + 2.0 * s[i]);
            }
            let (lo, hi) = if lo.is_finite() { pad(lo, hi) } else { (-1.0, 1.0) };
            let t_max = frame.regression_times.iter().copied().fold(1.0, f64::max);
            let t_min = frame.regression_times.iter().copied().fold(0.0, f64::min);
            let mut chart = ChartBuilder::on(panel)
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(55)
                .build_cartesian_2d(t_min..t_max, lo..hi)
                .map_err(plot_error)?;
            chart
                .configure_mesh()
                .x_desc("normalised time")
                .y_desc(if frame.oriented {
                    format!("c{dim} = (R^T (x - {}))_{dim}", frame.object)
                } else {
                    format!("c{dim} = x{dim} - {}{dim}", frame.object)
                })
                .y_label_formatter(&|y| number(*y))
                .draw()
                .map_err(plot_error)?;
            let upper: Vec<(f64, f64)> = frame
                .regression_times
                .iter()
                .zip(frame.regression_mean.iter().zip(&frame.regression_sd))
                .map(|(t, (m, s))| (*t, m[i] + 2.0 * s[i]))
                .collect();
            let mut band = upper.clone();
            band.extend(
                frame
                    .regression_times
                    .iter()
                    .zip(frame.regression_mean.iter().zip(&frame.regression_sd))
                    .rev()
                    .map(|(t, (m, s))| (*t, m[i] - 2.0 * s[i])),
            );
            chart.draw_series(std::iter::once(Polygon::new(band, RED.mix(0.15)))).map_err(plot_error)?;
            for (k, mean) in frame.means.iter().enumerate() {
                let cov = &frame.covariances[k];
                let points = ellipse((mean[0], mean[dim]), cov[0][0], cov[0][dim], cov[dim][dim]);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        points,
                        BLUE.mix(0.4 + 0.6 * frame.weights[k].min(1.0)),
                    )))
                    .map_err(plot_error)?;
            }
            let mean_line: Vec<(f64, f64)> =
                frame.regression_times.iter().zip(&frame.regression_mean).map(|(t, m)| (*t, m[i])).collect();
            chart.draw_series(LineSeries::new(mean_line, RED.stroke_width(2))).map_err(plot_error)?;
        }
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// One panel of [`against_rotation`]: a metric's median over seeds (p25-p75 whiskers) per arm
/// against the rotation angle.
#[derive(Debug, Clone)]
pub struct RotationPanel {
    /// Y axis label.
    pub y_label: String,
    /// Per arm, its points (x in degrees).
    pub arms: Vec<(String, Vec<ScalingPoint>)>,
    /// A fixed y range (e.g. 0 to 1 for a success rate); `None` fits the data from 0.
    pub y_range: Option<(f64, f64)>,
    /// A threshold drawn as a dashed line (e.g. the success radius of a distance), labelled.
    pub threshold: Option<(f64, String)>,
}

/// Panels stacked vertically, each a line per arm through its medians against the angle the
/// objects were turned by (degrees), on a linear axis.
pub fn against_rotation(title: &str, panels: &[RotationPanel]) -> anyhow::Result<String> {
    let mut svg = String::new();
    {
        let height = 320 * panels.len().max(1) as u32 + 40;
        let root = SVGBackend::with_string(&mut svg, (820, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(plot_error)?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            let points = || panel.arms.iter().flat_map(|(_, p)| p.iter());
            let x_min = points().map(|p| p.x).fold(f64::INFINITY, f64::min);
            let x_max = points().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
            let (x_min, x_max) = if x_min.is_finite() { pad(x_min, x_max) } else { (0.0, 1.0) };
            let (y_min, y_max) = panel.y_range.unwrap_or_else(|| {
                let top = points()
                    .flat_map(|p| [p.median, p.p75])
                    .chain(panel.threshold.iter().map(|t| t.0))
                    .filter(|v| v.is_finite())
                    .fold(0.0, f64::max);
                (0.0, if top > 0.0 { top * 1.1 } else { 1.0 })
            });
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(x_min..x_max, y_min..y_max)
                .map_err(plot_error)?;
            chart
                .configure_mesh()
                .x_desc("rotation of the objects from the demonstrations (degrees)")
                .y_desc(panel.y_label.as_str())
                .x_label_formatter(&|x| number(*x))
                .y_label_formatter(&|y| number(*y))
                .draw()
                .map_err(plot_error)?;
            if let Some((level, label)) = &panel.threshold {
                let grey = RGBColor(110, 110, 110);
                chart
                    .draw_series(DashedLineSeries::new([(x_min, *level), (x_max, *level)], 6, 4, grey.stroke_width(1)))
                    .map_err(plot_error)?
                    .label(label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
            }
            for (i, (name, group)) in panel.arms.iter().enumerate() {
                let colour = arm_colour(i);
                let line: Vec<(f64, f64)> = group.iter().map(|p| (p.x, p.median)).collect();
                chart
                    .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
                    .map_err(plot_error)?
                    .label(name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
                chart
                    .draw_series(line.iter().map(|&(x, y)| Circle::new((x, y), 4, colour.filled())))
                    .map_err(plot_error)?;
                for p in group {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(p.x, p.p25), (p.x, p.p75)],
                            colour.stroke_width(1),
                        )))
                        .map_err(plot_error)?;
                }
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::MiddleRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(plot_error)?;
        }
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipse_of_a_diagonal_covariance_has_two_sd_semi_axes() {
        let points = ellipse((1.0, 2.0), 4.0, 0.0, 1.0);
        let max_x = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        let max_y = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        assert!((max_x - (1.0 + 4.0)).abs() < 1e-9, "{max_x}");
        assert!((max_y - (2.0 + 2.0)).abs() < 1e-2, "{max_y}");
    }

    #[test]
    fn ellipse_of_a_correlated_covariance_leans_along_the_correlation() {
        let points = ellipse((0.0, 0.0), 1.0, 0.9, 1.0);
        let far =
            points.iter().copied().max_by(|a, b| (a.0 * a.0 + a.1 * a.1).total_cmp(&(b.0 * b.0 + b.1 * b.1))).unwrap();
        assert!(far.0 * far.1 > 0.0, "the long axis should lie along x = y: {far:?}");
    }

    #[test]
    fn trajectory_figure_draws_dashed_demos_and_red_reproduction() {
        let scene = Scene {
            demonstrations: vec![vec![(0.0, 0.0), (1.0, 1.0), (2.0, 1.5)]],
            reproductions: vec![vec![(0.0, 0.1), (1.0, 1.1)]],
            objects: vec![("File".into(), (1.0, 1.0))],
            walls: vec![(1.5, 0.8)],
            frames: Vec::new(),
        };
        let svg = trajectories("T", &scene).unwrap();
        assert!(svg.contains("File") && svg.contains("reproduction") && svg.contains("demonstration"));
        assert!(svg.contains("#FF0000") || svg.to_lowercase().contains("#ff0000"), "no red path");
    }

    #[test]
    fn rotation_figure_has_a_line_per_arm_and_the_threshold() {
        // Both arms are named in the legend, the threshold's label is drawn, and every
        // angle gets a marker per arm (2 arms x 3 angles = 6 circles in one panel).
        let point = |x: f64, m: f64| ScalingPoint { x, median: m, p25: m - 0.1, p75: m + 0.1, lower_bound: false };
        let panel = RotationPanel {
            y_label: "success rate".into(),
            arms: vec![
                ("translation".into(), vec![point(0.0, 1.0), point(90.0, 0.1), point(180.0, 0.0)]),
                ("oriented".into(), vec![point(0.0, 1.0), point(90.0, 0.9), point(180.0, 0.95)]),
            ],
            y_range: Some((0.0, 1.05)),
            threshold: Some((0.95, "target".into())),
        };
        let svg = against_rotation("T", &[panel]).unwrap();
        assert!(svg.contains("translation") && svg.contains("oriented") && svg.contains("target"));
        assert_eq!(svg.matches("<circle").count(), 6, "{svg}");
    }
}
