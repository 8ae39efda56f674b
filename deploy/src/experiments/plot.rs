//! PNG line charts of the trials: one value against sigma, a line per configuration, like
//! the panels of the paper's Figure 6.
//!
//! Text is drawn with a TrueType font read at run time (plotters' `ab_glyph` text), so the
//! build needs no fontconfig: `DISASM_FONT` names the file, otherwise the usual places of
//! DejaVu Sans and Liberation Sans are tried. Without a font no chart is drawn and the
//! caller says so; the numbers are in the CSV and the report either way.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;

/// Where a sans-serif TrueType font usually is on Linux.
const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
];

/// The font plotters draws text with, registered once per process as `sans-serif`; every
/// chart of `disasm` calls this before drawing text.
pub fn font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let candidates: Vec<PathBuf> = match std::env::var_os("DISASM_FONT") {
            Some(p) => vec![PathBuf::from(p)],
            None => FONT_CANDIDATES.iter().map(PathBuf::from).collect(),
        };
        let Some((path, bytes)) = candidates
            .iter()
            .find_map(|p| std::fs::read(p).ok().map(|b| (p, b)))
        else {
            return Err(format!(
                "no TrueType font for the charts' text (looked for {}); install \
                 fonts-dejavu-core or set DISASM_FONT to a .ttf file",
                candidates
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        };
        // Registered fonts live as long as the process.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("{}: not a TrueType font", path.display()))
    })
    .clone()
}

/// One line of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Its legend.
    pub label: String,
    /// `(sigma_mm, value)`, in order of sigma.
    pub points: Vec<(f64, f64)>,
}

/// One chart.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Its caption.
    pub title: String,
    /// The x axis' label.
    pub x_label: String,
    /// The y axis' label.
    pub y_label: String,
    /// The y axis' range.
    pub y_range: std::ops::Range<f64>,
    /// Its lines.
    pub series: Vec<Series>,
}

const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// Draws `chart` into the PNG file `path`, 800 x 500 pixels.
pub fn draw(path: &Path, chart: &Chart) -> Result<(), String> {
    font()?;
    let fail = |e: &dyn std::fmt::Display| format!("drawing {}: {e}", path.display());
    let x_max = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(0.0_f64, f64::max);
    let x_range = -0.1..(x_max + 0.1).max(1.0);
    let legend = legend_place(chart, &x_range);
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut cc = ChartBuilder::on(&root)
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .caption(&chart.title, ("sans-serif", 22))
        .build_cartesian_2d(x_range.clone(), chart.y_range.clone())
        .map_err(|e| fail(&e))?;
    cc.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(&chart.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(|e| fail(&e))?;
    for (series, colour) in chart.series.iter().zip(COLOURS.iter().cycle()) {
        let colour = *colour;
        cc.draw_series(LineSeries::new(
            series.points.iter().copied(),
            colour.stroke_width(2),
        ))
        .map_err(|e| fail(&e))?
        .label(&series.label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        cc.draw_series(
            series
                .points
                .iter()
                .map(|&p| Circle::new(p, 4, colour.filled())),
        )
        .map_err(|e| fail(&e))?;
    }
    cc.configure_series_labels()
        .position(legend)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}

/// Where the legend hides the least of the lines: of the plot's corners and the middles of
/// its sides, the place whose legend-sized box (a third of the width, a fifth of the height)
/// the fewest points along the lines fall into; the first such place in the order below.
fn legend_place(chart: &Chart, x_range: &std::ops::Range<f64>) -> SeriesLabelPosition {
    use SeriesLabelPosition::*;
    // (place, x range and y range of its box, as fractions of the plot area)
    const PLACES: [(SeriesLabelPosition, [f64; 2], [f64; 2]); 6] = [
        (LowerRight, [0.67, 1.0], [0.0, 0.2]),
        (MiddleRight, [0.67, 1.0], [0.4, 0.6]),
        (UpperRight, [0.67, 1.0], [0.8, 1.0]),
        (LowerLeft, [0.0, 0.33], [0.0, 0.2]),
        (MiddleLeft, [0.0, 0.33], [0.4, 0.6]),
        (UpperLeft, [0.0, 0.33], [0.8, 1.0]),
    ];
    let unit = |v: f64, r: &std::ops::Range<f64>| (v - r.start) / (r.end - r.start);
    // Every point, and nine more along each segment of each line, in plot fractions.
    let samples: Vec<(f64, f64)> = chart
        .series
        .iter()
        .flat_map(|s| s.points.windows(2))
        .flat_map(|w| {
            (1..10).map(move |k| {
                let t = k as f64 / 10.0;
                (
                    w[0].0 + t * (w[1].0 - w[0].0),
                    w[0].1 + t * (w[1].1 - w[0].1),
                )
            })
        })
        .chain(chart.series.iter().flat_map(|s| s.points.iter().copied()))
        .map(|(x, y)| (unit(x, x_range), unit(y, &chart.y_range)))
        .collect();
    let hidden = |bx: [f64; 2], by: [f64; 2]| {
        samples
            .iter()
            .filter(|(x, y)| (bx[0]..=bx[1]).contains(x) && (by[0]..=by[1]).contains(y))
            .count()
    };
    PLACES
        .iter()
        .min_by_key(|(_, bx, by)| hidden(*bx, *by))
        .map_or(LowerRight, |(place, _, _)| place.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_legend_goes_where_no_line_runs() {
        let chart = |series: Vec<Vec<(f64, f64)>>| Chart {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            y_range: 0.0..105.0,
            series: series
                .into_iter()
                .map(|points| Series {
                    label: "s".into(),
                    points,
                })
                .collect(),
        };
        let sigmas = [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0];
        let line = |ys: [f64; 7]| sigmas.iter().copied().zip(ys).collect::<Vec<_>>();
        let x = -0.1..5.1;
        // Figure 6 (b): one method at 100 %, the other low at first and rising to 37 %.
        let with_obstacles = chart(vec![
            line([100.0; 7]),
            line([14.2, 0.8, 3.0, 8.8, 16.0, 27.3, 37.2]),
        ]);
        assert!(matches!(
            legend_place(&with_obstacles, &x),
            SeriesLabelPosition::MiddleRight
        ));
        // Figure 6 (a): the other falls from 100 % to 4.5 %: the lower right is taken.
        let without = chart(vec![
            line([100.0; 7]),
            line([100.0, 99.8, 76.8, 29.0, 14.0, 8.5, 4.5]),
        ]);
        assert!(!matches!(
            legend_place(&without, &x),
            SeriesLabelPosition::LowerRight | SeriesLabelPosition::UpperRight
        ));
    }

    #[test]
    fn a_chart_is_a_png_or_a_named_reason() {
        let dir = std::env::temp_dir().join(format!("disasm-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("success.png");
        let chart = Chart {
            title: "success".into(),
            x_label: "sigma (mm)".into(),
            y_label: "success rate (%)".into(),
            y_range: 0.0..105.0,
            series: vec![Series {
                label: "neurosymbolic".into(),
                points: vec![(0.0, 100.0), (1.0, 100.0), (2.0, 99.0)],
            }],
        };
        match draw(&path, &chart) {
            Ok(()) => {
                let bytes = std::fs::read(&path).expect("the chart was written");
                assert_eq!(&bytes[1..4], b"PNG");
            }
            // A machine without a font gets the reason, not a panic or a blank file.
            Err(e) => {
                assert!(e.contains("font"), "{e}");
                assert!(!path.exists());
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
