//! The thesis' kinds of figures, as PNG or SVG: learning curves with a one-standard-deviation
//! band over seeds (thesis Fig. 2.8), side-by-side panels (Fig. 2.9), grouped bar charts of
//! per-action values with per-bar colours (Q-values of Fig. 2.10, later U(a) and I(a)), and
//! heatmaps of state visitation (Fig. 3.8).
//!
//! Each figure function writes the format its path's extension names (`.png` or `.svg`), through
//! [`agir_learn::atomic::write_atomic`]. Text is drawn with DejaVu Sans, bundled in the crate
//! (`assets/DejaVuSans.ttf`), so rendering never looks for system fonts.
//!
//! Curves over seeds are first put on a common x grid: each seed logs at its own steps, so
//! [`mean_std_over_seeds`] resamples every seed's curve onto `grid` before taking the mean and the
//! sample standard deviation ([`crate::summary::mean_std`]) point by point.

use std::path::{Path, PathBuf};
use std::sync::{Once, OnceLock};

use ab_glyph::{point, Font as _, FontRef, PxScale, ScaleFont as _};
use plotters_backend::{BackendColor, BackendCoord, DrawingErrorKind};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use agir_learn::atomic::write_atomic;

use crate::summary::mean_std;

/// The bundled font (DejaVu Sans 2.37; licence in `assets/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family name every text style uses; the bundled font is registered under it.
const FAMILY: &str = "sans-serif";

/// Size in pixels of a figure with one chart.
pub const FIGURE_SIZE: (u32, u32) = (800, 540);

/// Size in pixels of each panel of [`panels`].
pub const PANEL_SIZE: (u32, u32) = (640, 480);

const TITLE_SIZE: f64 = 22.0;
const DESC_SIZE: f64 = 17.0;
const LABEL_SIZE: f64 = 14.0;

fn ensure_font() {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        if register_font(FAMILY, FontStyle::Normal, FONT).is_err() {
            panic!("the bundled DejaVuSans.ttf is not a valid font");
        }
    });
}

/// What can go wrong drawing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The path's extension is neither `png` nor `svg`.
    #[error("cannot tell the figure format of {0}: name it .png or .svg")]
    UnsupportedFormat(PathBuf),
    /// The data cannot be drawn as given.
    #[error("cannot draw figure: {0}")]
    Input(String),
    /// The drawing library failed.
    #[error("drawing {path} failed: {message}")]
    Draw {
        /// The figure.
        path: PathBuf,
        /// What plotters or the PNG encoder said.
        message: String,
    },
    /// Writing the file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The figure.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// A colour in sRGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Colour {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
}

impl Colour {
    /// A colour from its red, green and blue parts.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Self { r, g, b }
    }

    /// Ten distinct colours (matplotlib's `tab10`), one per method.
    pub const PALETTE: [Colour; 10] = [
        Colour::rgb(31, 119, 180),
        Colour::rgb(255, 127, 14),
        Colour::rgb(44, 160, 44),
        Colour::rgb(214, 39, 40),
        Colour::rgb(148, 103, 189),
        Colour::rgb(140, 86, 75),
        Colour::rgb(227, 119, 194),
        Colour::rgb(127, 127, 127),
        Colour::rgb(188, 189, 34),
        Colour::rgb(23, 190, 207),
    ];

    /// Colour of an action the environment accepted (bar charts of per-action values).
    pub const VALID: Colour = Colour::rgb(44, 160, 44);

    /// Colour of an action the environment rejected with feedback (a forbidden action).
    pub const REJECTED: Colour = Colour::rgb(214, 39, 40);

    /// The `i`-th palette colour, cycling.
    pub fn palette(i: usize) -> Self {
        Self::PALETTE[i % Self::PALETTE.len()]
    }

    /// This colour mixed with white: 0 keeps it, 1 gives white.
    pub fn lighter(self, amount: f64) -> Self {
        let a = amount.clamp(0.0, 1.0);
        let mix = |c: u8| (c as f64 + (255.0 - c as f64) * a).round() as u8;
        Self::rgb(mix(self.r), mix(self.g), mix(self.b))
    }

    fn rgb_color(self) -> RGBColor {
        RGBColor(self.r, self.g, self.b)
    }
}

/// One curve of a [`curves`] figure: a mean line and, when `std` is not empty, a shaded band
/// from `mean - std` to `mean + std`. Non-finite points are left out (a gap in the band).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; empty for no legend entry.
    pub label: String,
    /// X coordinates, increasing.
    pub x: Vec<f64>,
    /// Mean at each x.
    pub mean: Vec<f64>,
    /// Standard deviation at each x, or empty for a plain line.
    pub std: Vec<f64>,
    /// Line colour; the band is the same colour, translucent.
    pub colour: Colour,
}

impl Series {
    /// A curve with a standard-deviation band.
    pub fn new(
        label: impl Into<String>,
        x: Vec<f64>,
        mean: Vec<f64>,
        std: Vec<f64>,
        colour: Colour,
    ) -> Self {
        Self {
            label: label.into(),
            x,
            mean,
            std,
            colour,
        }
    }

    /// A plain line with no band.
    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, colour: Colour) -> Self {
        Self::new(label, x, y, Vec::new(), colour)
    }

    /// The mean and standard deviation over seeds of `runs` (one `(x, y)` curve per seed) on
    /// `grid`, as [`mean_std_over_seeds`] computes them.
    pub fn from_seeds(
        label: impl Into<String>,
        runs: &[(Vec<f64>, Vec<f64>)],
        grid: &[f64],
        colour: Colour,
    ) -> Self {
        let (mean, std) = mean_std_over_seeds(runs, grid);
        Self::new(label, grid.to_vec(), mean, std, colour)
    }

    fn check(&self) -> Result<(), PlotError> {
        if self.x.len() != self.mean.len()
            || !(self.std.is_empty() || self.std.len() == self.x.len())
        {
            return Err(PlotError::Input(format!(
                "series `{}` has {} x, {} mean and {} std values: give as many of each (or no \
                 std)",
                self.label,
                self.x.len(),
                self.mean.len(),
                self.std.len()
            )));
        }
        Ok(())
    }

    /// `(x, mean, lower, upper)` of each drawable point.
    fn points(&self) -> impl Iterator<Item = (f64, f64, f64, f64)> + '_ {
        (0..self.x.len()).filter_map(move |i| {
            let s = self.std.get(i).copied().unwrap_or(0.0);
            let (x, m) = (self.x[i], self.mean[i]);
            (x.is_finite() && m.is_finite() && s.is_finite()).then_some((x, m, m - s, m + s))
        })
    }
}

/// One group of bars of a bar chart: a value per category, all in the group's colour unless
/// `bar_colours` gives each bar its own (valid actions green, rejected ones red, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    /// Legend text; empty for no legend entry.
    pub label: String,
    /// One value per category.
    pub values: Vec<f64>,
    /// Colour of the group's bars and legend entry.
    pub colour: Colour,
    /// One colour per bar, overriding `colour`; empty to use `colour` everywhere.
    pub bar_colours: Vec<Colour>,
}

impl BarGroup {
    /// A group with one colour.
    pub fn new(label: impl Into<String>, values: Vec<f64>, colour: Colour) -> Self {
        Self {
            label: label.into(),
            values,
            colour,
            bar_colours: Vec::new(),
        }
    }

    /// Gives each bar its own colour.
    pub fn with_bar_colours(mut self, bar_colours: Vec<Colour>) -> Self {
        self.bar_colours = bar_colours;
        self
    }

    fn colour_of(&self, i: usize) -> Colour {
        self.bar_colours.get(i).copied().unwrap_or(self.colour)
    }
}

/// Values on a `width` x `height` grid of cells, row-major (`values[y * width + x]`, row 0 drawn
/// at the top, as a grid world is shown). NaN cells (walls, unreachable cells) are drawn grey.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `width * height` values, row-major.
    pub values: Vec<f64>,
    /// Colour by `ln(1 + v)` instead of `v`: visitation counts span orders of magnitude.
    /// Needs non-negative values.
    pub log_scale: bool,
}

/// What a panel shows.
#[derive(Debug, Clone, PartialEq)]
pub enum PanelKind {
    /// Curves with bands.
    Curves(Vec<Series>),
    /// Grouped bars, one slot per category, one bar per group in each slot.
    Bars {
        /// Category names along x (for example the 15 actions).
        categories: Vec<String>,
        /// The groups (for example one per method).
        groups: Vec<BarGroup>,
        /// Extra legend entries explaining per-bar colours (for example "valid action").
        legend: Vec<(String, Colour)>,
    },
    /// A heatmap with a colour bar.
    Heatmap(Heatmap),
}

/// One chart of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// X axis description.
    pub x_label: String,
    /// Y axis description.
    pub y_label: String,
    /// Fixed y range (to compare panels on one scale); `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// The content.
    pub kind: PanelKind,
}

impl Panel {
    /// A panel of curves.
    pub fn curves(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            y_range: None,
            kind: PanelKind::Curves(series),
        }
    }

    /// A panel of grouped bars.
    pub fn bars(
        title: impl Into<String>,
        y_label: impl Into<String>,
        categories: Vec<String>,
        groups: Vec<BarGroup>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: String::new(),
            y_label: y_label.into(),
            y_range: None,
            kind: PanelKind::Bars {
                categories,
                groups,
                legend: Vec::new(),
            },
        }
    }

    /// A heatmap panel; axes are the grid's columns and rows.
    pub fn heatmap(title: impl Into<String>, heatmap: Heatmap) -> Self {
        Self {
            title: title.into(),
            x_label: "x".into(),
            y_label: "y".into(),
            y_range: None,
            kind: PanelKind::Heatmap(heatmap),
        }
    }

    /// Fixes the y range (ignored by heatmaps).
    pub fn with_y_range(mut self, low: f64, high: f64) -> Self {
        self.y_range = Some((low, high));
        self
    }

    /// Sets the x axis description.
    pub fn with_x_label(mut self, x_label: impl Into<String>) -> Self {
        self.x_label = x_label.into();
        self
    }

    /// Adds legend entries for per-bar colours (only bar panels show them).
    pub fn with_legend(mut self, entries: Vec<(String, Colour)>) -> Self {
        if let PanelKind::Bars { legend, .. } = &mut self.kind {
            legend.extend(entries);
        }
        self
    }

    fn check(&self) -> Result<(), PlotError> {
        if let Some((lo, hi)) = self.y_range {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(PlotError::Input(format!(
                    "panel `{}`: y range {lo}..{hi} is not an increasing finite range",
                    self.title
                )));
            }
        }
        match &self.kind {
            PanelKind::Curves(series) => series.iter().try_for_each(Series::check),
            PanelKind::Bars {
                categories, groups, ..
            } => {
                if categories.is_empty() {
                    return Err(PlotError::Input(format!(
                        "bar panel `{}` has no category",
                        self.title
                    )));
                }
                for g in groups {
                    if g.values.len() != categories.len()
                        || !(g.bar_colours.is_empty() || g.bar_colours.len() == categories.len())
                    {
                        return Err(PlotError::Input(format!(
                            "bar group `{}` has {} values and {} bar colours for {} categories: \
                             give one value (and one colour, if any) per category",
                            g.label,
                            g.values.len(),
                            g.bar_colours.len(),
                            categories.len()
                        )));
                    }
                }
                Ok(())
            }
            PanelKind::Heatmap(h) => {
                if h.width == 0 || h.height == 0 || h.values.len() != h.width * h.height {
                    return Err(PlotError::Input(format!(
                        "heatmap `{}` is {}x{} but has {} values: give width * height values, \
                         row-major",
                        self.title,
                        h.width,
                        h.height,
                        h.values.len()
                    )));
                }
                if h.log_scale && h.values.iter().any(|v| *v < 0.0) {
                    return Err(PlotError::Input(format!(
                        "heatmap `{}` has negative values on a log scale",
                        self.title
                    )));
                }
                Ok(())
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Figure functions

/// Learning curves (thesis Fig. 2.8): each series' mean as a line over a translucent band of one
/// standard deviation.
pub fn curves(
    path: impl AsRef<Path>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    let panel = Panel::curves(title, x_label, y_label, series.to_vec());
    render(path.as_ref(), FIGURE_SIZE, std::slice::from_ref(&panel), 1)
}

/// Several panels side by side in one figure (for example success rate and forbidden actions of
/// both methods): one row of up to three panels, else a grid as square as possible (four panels
/// make 2x2, as thesis Fig. 2.10).
pub fn panels(path: impl AsRef<Path>, panels: &[Panel]) -> Result<(), PlotError> {
    let n = panels.len();
    let columns = if n <= 3 {
        n.max(1)
    } else {
        (n as f64).sqrt().ceil() as usize
    };
    panels_grid(path, panels, columns)
}

/// Panels in a grid of `columns` columns, filled row by row.
pub fn panels_grid(
    path: impl AsRef<Path>,
    panels: &[Panel],
    columns: usize,
) -> Result<(), PlotError> {
    if panels.is_empty() || columns == 0 {
        return Err(PlotError::Input(
            "a figure needs at least one panel and one column".into(),
        ));
    }
    let columns = columns.min(panels.len());
    let rows = panels.len().div_ceil(columns);
    let size = (PANEL_SIZE.0 * columns as u32, PANEL_SIZE.1 * rows as u32);
    render(path.as_ref(), size, panels, columns)
}

/// A grouped bar chart: one slot per category (for example the 15 actions of one state), one bar
/// per group in each slot (for example one per method), bars coloured per group or per bar.
pub fn bars(
    path: impl AsRef<Path>,
    title: &str,
    y_label: &str,
    categories: &[String],
    groups: &[BarGroup],
) -> Result<(), PlotError> {
    let panel = Panel::bars(title, y_label, categories.to_vec(), groups.to_vec());
    render(path.as_ref(), FIGURE_SIZE, std::slice::from_ref(&panel), 1)
}

/// A heatmap of `width` x `height` cells (thesis Fig. 3.8, state visitation), row-major values,
/// row 0 at the top, linear colour scale. For a log scale use [`panels`] with
/// [`Panel::heatmap`]. The figure's size keeps cells square.
pub fn heatmap(
    path: impl AsRef<Path>,
    title: &str,
    width: usize,
    height: usize,
    values: &[f64],
) -> Result<(), PlotError> {
    let panel = Panel::heatmap(
        title,
        Heatmap {
            width,
            height,
            values: values.to_vec(),
            log_scale: false,
        },
    );
    panel.check()?;
    let cell = (520 / width.max(height)).clamp(4, 48) as u32;
    let size = (
        cell * width as u32 + 60 + COLOUR_BAR_WIDTH + 30,
        cell * height as u32 + 40 + 50 + 20,
    );
    render(path.as_ref(), size, std::slice::from_ref(&panel), 1)
}

// ---------------------------------------------------------------------------------------------
// Curves over seeds

/// How a curve is read between its logged points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Straight line between neighbouring points.
    #[default]
    Linear,
    /// The last logged value holds until the next one.
    Step,
}

/// `n` evenly spaced values from `start` to `end`, both included.
pub fn linspace(start: f64, end: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![start],
        _ => (0..n)
            .map(|i| start + (end - start) * i as f64 / (n - 1) as f64)
            .collect(),
    }
}

/// The curve `(x, y)` read at each point of `grid`. Points with a non-finite coordinate are
/// ignored; `x` need not be sorted. A grid point outside the curve's x range is NaN: a seed that
/// stopped early says nothing about later frames.
pub fn resample(x: &[f64], y: &[f64], grid: &[f64], interpolation: Interpolation) -> Vec<f64> {
    let mut pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .map(|(a, b)| (*a, *b))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    grid.iter()
        .map(|&g| {
            let (Some(first), Some(last)) = (pts.first(), pts.last()) else {
                return f64::NAN;
            };
            if !(g >= first.0 && g <= last.0) {
                return f64::NAN;
            }
            // First point with x > g; the one before it has x <= g.
            let hi = pts.partition_point(|p| p.0 <= g);
            let (x0, y0) = pts[hi - 1];
            match (interpolation, pts.get(hi)) {
                (Interpolation::Linear, Some(&(x1, y1))) if x1 > x0 => {
                    y0 + (y1 - y0) * (g - x0) / (x1 - x0)
                }
                _ => y0,
            }
        })
        .collect()
}

/// Mean and sample standard deviation over seeds of `runs` (one `(x, y)` curve per seed) at
/// each point of `grid`, each seed linearly interpolated ([`resample`]). At a grid point only the
/// seeds whose curve covers it count; with none the point is NaN (and is not drawn).
pub fn mean_std_over_seeds(runs: &[(Vec<f64>, Vec<f64>)], grid: &[f64]) -> (Vec<f64>, Vec<f64>) {
    mean_std_over_seeds_with(runs, grid, Interpolation::Linear)
}

/// [`mean_std_over_seeds`] with a choice of interpolation.
pub fn mean_std_over_seeds_with(
    runs: &[(Vec<f64>, Vec<f64>)],
    grid: &[f64],
    interpolation: Interpolation,
) -> (Vec<f64>, Vec<f64>) {
    let resampled: Vec<Vec<f64>> = runs
        .iter()
        .map(|(x, y)| resample(x, y, grid, interpolation))
        .collect();
    let mut values = Vec::with_capacity(runs.len());
    (0..grid.len())
        .map(|i| {
            values.clear();
            values.extend(resampled.iter().map(|r| r[i]).filter(|v| !v.is_nan()));
            mean_std(&values)
        })
        .unzip()
}

/// Trailing rolling mean over `window` points (pandas' `rolling(window, min_periods=1)`): point
/// `i` is the mean of the finite values among `y[i + 1 - window ..= i]`, NaN if there are none.
/// A window of 0 or 1 returns `y` unchanged.
pub fn rolling_mean(y: &[f64], window: usize) -> Vec<f64> {
    if window <= 1 {
        return y.to_vec();
    }
    (0..y.len())
        .map(|i| {
            let w = &y[(i + 1).saturating_sub(window)..=i];
            let (sum, n) = w
                .iter()
                .filter(|v| v.is_finite())
                .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
            if n == 0 {
                f64::NAN
            } else {
                sum / n as f64
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Rendering

enum Format {
    Png,
    Svg,
}

fn format_of(path: &Path) -> Result<Format, PlotError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        _ => Err(PlotError::UnsupportedFormat(path.to_path_buf())),
    }
}

/// Why a draw call failed, as text (plotters' errors carry the backend's type).
type DrawResult<T = ()> = Result<T, String>;

fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn render(
    path: &Path,
    size: (u32, u32),
    panels: &[Panel],
    columns: usize,
) -> Result<(), PlotError> {
    panels.iter().try_for_each(Panel::check)?;
    let format = format_of(path)?;
    ensure_font();
    let draw_err = |message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    let bytes = match format {
        Format::Png => {
            let mut pixels = vec![255u8; size.0 as usize * size.1 as usize * 3];
            {
                let root =
                    CrispText(BitMapBackend::with_buffer(&mut pixels, size)).into_drawing_area();
                draw_figure(&root, panels, columns).map_err(draw_err)?;
                root.present().map_err(|e| draw_err(de(e)))?;
            }
            encode_png(&pixels, size).map_err(draw_err)?
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                draw_figure(&root, panels, columns).map_err(draw_err)?;
                root.present().map_err(|e| draw_err(de(e)))?;
            }
            svg.into_bytes()
        }
    };
    write_atomic(path, &bytes).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The bundled font, parsed once.
fn font() -> &'static FontRef<'static> {
    static PARSED: OnceLock<FontRef<'static>> = OnceLock::new();
    PARSED.get_or_init(|| FontRef::try_from_slice(FONT).expect("the bundled font is a valid TTF"))
}

/// Width (advances and kerning) and height (ascent to descent) in pixels of `text` at `size`.
fn text_box(text: &str, size: f64) -> (f32, f32) {
    let font = font().as_scaled(PxScale::from(size as f32));
    let mut x = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            x += font.kern(p, id);
        }
        x += font.h_advance(id);
        prev = Some(id);
    }
    (x, font.ascent() - font.descent())
}

/// Every covered pixel of `text` at `size` as `(x, y, coverage)`, relative to the top left of
/// its [`text_box`], each glyph placed where its outline says.
fn rasterise(text: &str, size: f64) -> Vec<(i32, i32, f32)> {
    let font = font().as_scaled(PxScale::from(size as f32));
    let mut pixels = Vec::new();
    let mut x = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            x += font.kern(p, id);
        }
        let glyph = id.with_scale_and_position(font.scale(), point(x, font.ascent()));
        if let Some(outline) = font.outline_glyph(glyph) {
            let b = outline.px_bounds();
            let (bx, by) = (b.min.x as i32, b.min.y as i32);
            outline.draw(|gx, gy, cov| pixels.push((bx + gx as i32, by + gy as i32, cov)));
        }
        x += font.h_advance(id);
        prev = Some(id);
    }
    pixels
}

/// A bitmap backend that draws text itself. plotters' `ab_glyph` text drops each glyph's left
/// side bearing, which squeezes some pairs together ("close" reads "dose") and spreads others;
/// this places every glyph by its outline bounds. Everything else goes to the inner backend.
struct CrispText<B>(B);

impl<B: DrawingBackend> DrawingBackend for CrispText<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<S: plotters_backend::BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let (w, h) = text_box(text, style.size());
        Ok((w.ceil() as u32, h.ceil() as u32))
    }

    fn draw_text<S: plotters_backend::BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let (w, h) = text_box(text, style.size());
        let (w, h) = (w.round() as i32, h.round() as i32);
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Center => -w / 2,
            HPos::Right => -w,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let transform = style.transform();
        let (width, height) = self.0.get_size();
        for (x, y, cov) in rasterise(text, style.size()) {
            let (tx, ty) = transform.transform(x + dx, y + dy);
            let (px, py) = (pos.0 + tx, pos.1 + ty);
            if cov > 0.0 && px >= 0 && py >= 0 && px < width as i32 && py < height as i32 {
                let alpha = color.alpha * f64::from(cov.min(1.0));
                self.0.draw_pixel(
                    (px, py),
                    BackendColor {
                        alpha,
                        rgb: color.rgb,
                    },
                )?;
            }
        }
        Ok(())
    }
}

fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> DrawResult<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(de)?;
        writer.write_image_data(rgb).map_err(de)?;
    }
    Ok(out)
}

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
    columns: usize,
) -> DrawResult {
    root.fill(&WHITE).map_err(de)?;
    let rows = panels.len().div_ceil(columns);
    let areas = root.split_evenly((rows, columns));
    for (area, panel) in areas.iter().zip(panels) {
        let body = area
            .titled(&panel.title, (FAMILY, TITLE_SIZE))
            .map_err(de)?;
        match &panel.kind {
            PanelKind::Curves(series) => draw_curves(&body, panel, series)?,
            PanelKind::Bars {
                categories,
                groups,
                legend,
            } => draw_bars(&body, panel, categories, groups, legend)?,
            PanelKind::Heatmap(h) => draw_heatmap(&body, panel, h)?,
        }
    }
    Ok(())
}

/// Tick text: 20000 as `20k`, 1500000 as `1.5M`, small values without float noise.
fn tick(v: f64) -> String {
    let a = v.abs();
    let (scaled, suffix) = if a >= 1e9 {
        (v / 1e9, "G")
    } else if a >= 1e6 {
        (v / 1e6, "M")
    } else if a >= 1e4 {
        (v / 1e3, "k")
    } else {
        (v, "")
    };
    let mut s = format!("{scaled:.4}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s == "-0" {
        s = "0".into();
    }
    s + suffix
}

/// `(low, high)` around the data with a margin, never empty.
fn padded_range(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 1e-12 {
            lo.abs() * 0.1
        } else {
            0.5
        };
        return (lo - d, hi + d);
    }
    let d = (hi - lo) * pad;
    (lo - d, hi + d)
}

fn min_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// The plot corner where a legend of `entries` entries covers the fewest data points.
fn quiet_corner(
    points: &[(f64, f64)],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    entries: usize,
) -> SeriesLabelPosition {
    let box_w = 0.4;
    let box_h = (0.06 * entries as f64 + 0.04).min(0.6);
    let corners = [
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0 - box_h),
        (SeriesLabelPosition::UpperRight, 1.0 - box_w, 1.0 - box_h),
        (SeriesLabelPosition::LowerRight, 1.0 - box_w, 0.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
    ];
    let mut best = (usize::MAX, SeriesLabelPosition::UpperLeft);
    for (pos, bx, by) in corners {
        let inside = points
            .iter()
            .filter(|(x, y)| {
                let u = (x - x0) / (x1 - x0);
                let v = (y - y0) / (y1 - y0);
                u >= bx && u <= bx + box_w && v >= by && v <= by + box_h
            })
            .count();
        if inside < best.0 {
            best = (inside, pos);
        }
    }
    best.1
}

fn draw_curves<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    series: &[Series],
) -> DrawResult {
    let (x_lo, x_hi) = min_max(series.iter().flat_map(|s| s.points().map(|p| p.0)));
    let (x_lo, x_hi) = if x_lo.is_finite() && x_hi > x_lo {
        (x_lo, x_hi)
    } else {
        padded_range(x_lo, x_hi, 0.0)
    };
    let (y_lo, y_hi) = panel.y_range.unwrap_or_else(|| {
        let (lo, hi) = min_max(
            series
                .iter()
                .flat_map(|s| s.points().flat_map(|p| [p.2, p.3])),
        );
        padded_range(lo, hi, 0.05)
    });
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_right(24)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style((FAMILY, LABEL_SIZE))
        .axis_desc_style((FAMILY, DESC_SIZE))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .bold_line_style(RGBColor(220, 220, 220))
        .light_line_style(RGBColor(246, 246, 246))
        .draw()
        .map_err(de)?;

    // Bands first, so every line is drawn over every band.
    for s in series.iter().filter(|s| !s.std.is_empty()) {
        let colour = s.colour.rgb_color();
        let pts: Vec<_> = s.points().collect();
        // A polygon per run of consecutive drawable points: a NaN leaves a gap.
        for run in contiguous_runs(&pts, s) {
            let mut outline: Vec<(f64, f64)> = run.iter().map(|p| (p.0, p.3)).collect();
            outline.extend(run.iter().rev().map(|p| (p.0, p.2)));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    outline,
                    colour.mix(0.2).filled(),
                )))
                .map_err(de)?;
        }
    }
    let mut labelled = 0;
    for s in series {
        let colour = s.colour.rgb_color();
        let pts: Vec<_> = s.points().collect();
        let mut first = true;
        for run in contiguous_runs(&pts, s) {
            let drawn = chart
                .draw_series(LineSeries::new(
                    run.iter().map(|p| (p.0, p.1)),
                    colour.stroke_width(2),
                ))
                .map_err(de)?;
            if first && !s.label.is_empty() {
                labelled += 1;
                drawn.label(s.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
                });
            }
            first = false;
        }
    }
    if labelled > 0 {
        let points: Vec<(f64, f64)> = series
            .iter()
            .flat_map(|s| {
                s.points()
                    .flat_map(|p| [(p.0, p.1), (p.0, p.2), (p.0, p.3)])
            })
            .collect();
        let corner = quiet_corner(&points, (x_lo, x_hi), (y_lo, y_hi), labelled);
        chart
            .configure_series_labels()
            .position(corner)
            .margin(10)
            .label_font((FAMILY, LABEL_SIZE))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(de)?;
    }
    Ok(())
}

/// A linear f64 axis whose ticks sit exactly at given points (category or cell centres), where
/// plotters' own axes would pick round numbers.
struct KeyedAxis {
    lo: f64,
    hi: f64,
    keys: Vec<f64>,
}

impl KeyedAxis {
    fn new(lo: f64, hi: f64, keys: Vec<f64>) -> Self {
        Self { lo, hi, keys }
    }
}

impl Ranged for KeyedAxis {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.lo) / (self.hi - self.lo);
        limit.0 + (t * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Ticks and labels only: no light mesh lines between categories.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.keys.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Splits a series' drawable points where the original index sequence has a gap.
fn contiguous_runs<'p>(
    pts: &'p [(f64, f64, f64, f64)],
    s: &Series,
) -> Vec<&'p [(f64, f64, f64, f64)]> {
    // Drawable points keep their order; a gap is where a non-drawable point sat between them.
    let drawable: Vec<bool> = (0..s.x.len())
        .map(|i| {
            let sd = s.std.get(i).copied().unwrap_or(0.0);
            s.x[i].is_finite() && s.mean[i].is_finite() && sd.is_finite()
        })
        .collect();
    let mut runs = Vec::new();
    let mut start = 0;
    let mut k = 0;
    let mut prev_drawable = false;
    for d in drawable {
        if d {
            if !prev_drawable && k > start {
                runs.push(&pts[start..k]);
                start = k;
            }
            k += 1;
        }
        prev_drawable = d;
    }
    if k > start {
        runs.push(&pts[start..k]);
    }
    runs
}

fn draw_bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    categories: &[String],
    groups: &[BarGroup],
    legend: &[(String, Colour)],
) -> DrawResult {
    let n = categories.len();
    let (y_lo, y_hi) = panel.y_range.unwrap_or_else(|| {
        let (lo, hi) = min_max(
            groups
                .iter()
                .flat_map(|g| g.values.iter().copied())
                .filter(|v| v.is_finite())
                .chain([0.0]),
        );
        let (plo, phi) = padded_range(lo, hi, 0.08);
        // Bars grow from zero: no margin below a zero baseline.
        (
            if lo >= 0.0 { 0.0 } else { plo },
            if hi <= 0.0 { 0.0 } else { phi },
        )
    });

    // Category names are rotated when they do not fit their slot.
    let label_font = FontDesc::new(FontFamily::Name(FAMILY), LABEL_SIZE, FontStyle::Normal);
    let widest = categories
        .iter()
        .map(|c| label_font.box_size(c).map(|b| b.0).unwrap_or(0))
        .max()
        .unwrap_or(0);
    let plot_w = area.dim_in_pixel().0.saturating_sub(64 + 36) as f64;
    let rotate = widest as f64 > 0.9 * plot_w / n as f64;
    let x_area = if rotate {
        (widest + 24).min(area.dim_in_pixel().1 / 2)
    } else {
        40
    } + if panel.x_label.is_empty() { 0 } else { 22 };

    let centres: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_right(24)
        .x_label_area_size(x_area)
        .y_label_area_size(64)
        .build_cartesian_2d(KeyedAxis::new(-0.5, n as f64 - 0.5, centres), y_lo..y_hi)
        .map_err(de)?;
    // Rotated names are drawn below by hand: plotters centres a rotated label on its tick, which
    // pushes half of it over the axis.
    let name_of = |v: &f64| {
        let i = v.round();
        if !rotate && i >= 0.0 && (i as usize) < n && (v - i).abs() < 1e-6 {
            categories[i as usize].clone()
        } else {
            String::new()
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.disable_x_mesh()
        .y_desc(panel.y_label.as_str())
        .label_style((FAMILY, LABEL_SIZE))
        .axis_desc_style((FAMILY, DESC_SIZE))
        .x_labels(n)
        .x_label_formatter(&name_of)
        .y_label_formatter(&|v| tick(*v))
        .bold_line_style(RGBColor(220, 220, 220))
        .light_line_style(TRANSPARENT);
    if !panel.x_label.is_empty() {
        mesh.x_desc(panel.x_label.as_str());
    }
    mesh.draw().map_err(de)?;
    if rotate {
        // Read bottom to top, ending just below the tick (matplotlib's `rotation=90`).
        let style = TextStyle::from(label_font.clone())
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Right, VPos::Center));
        let (bx, by) = area.get_base_pixel();
        for (i, name) in categories.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(i as f64, y_lo));
            area.draw(&Text::new(
                name.as_str(),
                (px - bx, py - by + 10),
                style.clone(),
            ))
            .map_err(de)?;
        }
    }

    let g = groups.len().max(1);
    let slot = 0.8;
    let bar_w = slot / g as f64;
    let mut labelled = 0;
    for (j, group) in groups.iter().enumerate() {
        let rects = group
            .values
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(|(i, &v)| {
                let x0 = i as f64 - slot / 2.0 + j as f64 * bar_w;
                let x1 = x0 + bar_w * 0.9;
                let colour = group.colour_of(i).rgb_color();
                Rectangle::new([(x0, 0.0), (x1, v)], colour.filled())
            });
        let drawn = chart.draw_series(rects).map_err(de)?;
        if !group.label.is_empty() {
            labelled += 1;
            let colour = group.colour.rgb_color();
            drawn.label(group.label.as_str()).legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled())
            });
        }
    }
    for (label, colour) in legend {
        labelled += 1;
        let colour = colour.rgb_color();
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(de)?
            .label(label.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled()));
    }
    if y_lo < 0.0 && y_hi > 0.0 {
        chart
            .draw_series(LineSeries::new(
                [(-0.5, 0.0), (n as f64 - 0.5, 0.0)],
                BLACK.stroke_width(1),
            ))
            .map_err(de)?;
    }
    if labelled > 0 {
        let points: Vec<(f64, f64)> = groups
            .iter()
            .flat_map(|g| {
                g.values.iter().enumerate().flat_map(|(i, &v)| {
                    // A bar covers its whole height, so sample it.
                    (0..=8).map(move |k| (i as f64, v * k as f64 / 8.0))
                })
            })
            .collect();
        let corner = quiet_corner(&points, (-0.5, n as f64 - 0.5), (y_lo, y_hi), labelled);
        chart
            .configure_series_labels()
            .position(corner)
            .margin(10)
            .label_font((FAMILY, LABEL_SIZE))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(de)?;
    }
    Ok(())
}

/// Width in pixels of a heatmap's colour bar with its labels.
const COLOUR_BAR_WIDTH: u32 = 90;

/// Matplotlib's viridis at nine evenly spaced points.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// Viridis at `t` in [0, 1]: dark for little, yellow for much, readable in grey print.
fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let pos = t * (VIRIDIS.len() - 1) as f64;
    let i = (pos.floor() as usize).min(VIRIDIS.len() - 2);
    let f = pos - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let lerp = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round() as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Round numbers from `lo` to `hi` in steps of 1, 2 or 5 times a power of ten, about `n` of
/// them.
fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let raw = (hi - lo) / n.max(1) as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return vec![lo];
    }
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Ticks of a heatmap's colour bar in its scaled space: round numbers, or on a log scale 0 and
/// the powers of ten (with 2 and 5 times them when the data spans few decades).
fn colour_bar_ticks(lo: f64, hi: f64, log_scale: bool) -> Vec<f64> {
    if !log_scale {
        return nice_ticks(lo, hi, 5);
    }
    let max = hi.exp_m1();
    let decades = max.max(1.0).log10().ceil() as i32;
    let mut ticks = vec![0.0];
    for k in 0..=decades {
        let p = 10f64.powi(k);
        let multiples: &[f64] = if decades <= 2 {
            &[1.0, 2.0, 5.0]
        } else {
            &[1.0]
        };
        ticks.extend(multiples.iter().map(|m| m * p).filter(|v| *v <= max));
    }
    ticks
        .into_iter()
        .map(f64::ln_1p)
        .filter(|t| *t >= lo - 1e-9 && *t <= hi + 1e-9)
        .collect()
}

fn draw_heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    h: &Heatmap,
) -> DrawResult {
    let scale = |v: f64| if h.log_scale { v.ln_1p() } else { v };
    let unscale = |v: f64| if h.log_scale { v.exp_m1() } else { v };
    let (lo, hi) = min_max(
        h.values
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .map(scale),
    );
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        padded_range(lo, hi, 0.0)
    };
    let (w, ht) = (h.width as f64, h.height as f64);
    let (plot_area, bar_area) =
        area.split_horizontally(area.dim_in_pixel().0.saturating_sub(COLOUR_BAR_WIDTH) as i32);

    let stride = |n: usize| n.div_ceil(12).max(1);
    let x_keys: Vec<f64> = (0..h.width)
        .step_by(stride(h.width))
        .map(|i| i as f64 + 0.5)
        .collect();
    let y_keys: Vec<f64> = (0..h.height)
        .step_by(stride(h.height))
        .map(|r| ht - r as f64 - 0.5)
        .collect();
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(50)
        .build_cartesian_2d(
            KeyedAxis::new(0.0, w, x_keys),
            KeyedAxis::new(0.0, ht, y_keys),
        )
        .map_err(de)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style((FAMILY, LABEL_SIZE))
        .axis_desc_style((FAMILY, DESC_SIZE))
        .x_label_formatter(&|v| format!("{}", (v - 0.5).round()))
        .y_label_formatter(&|v| format!("{}", (ht - v - 0.5).round()))
        .draw()
        .map_err(de)?;
    let cells = (0..h.height).flat_map(|r| {
        (0..h.width).map(move |c| {
            let v = h.values[r * h.width + c];
            let colour = if v.is_finite() {
                viridis((scale(v) - lo) / (hi - lo))
            } else {
                RGBColor(190, 190, 190)
            };
            let (x, y) = (c as f64, ht - r as f64 - 1.0);
            Rectangle::new([(x, y), (x + 1.0, y + 1.0)], colour.filled())
        })
    });
    chart.draw_series(cells).map_err(de)?;

    // Colour bar: same top and bottom margins as the plot, so the two line up.
    let mut bar = ChartBuilder::on(&bar_area)
        .margin(10)
        .margin_right(4)
        .x_label_area_size(44)
        .y_label_area_size(0)
        .right_y_label_area_size(52)
        .build_cartesian_2d(
            0.0..1.0,
            KeyedAxis::new(lo, hi, colour_bar_ticks(lo, hi, h.log_scale)),
        )
        .map_err(de)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style((FAMILY, LABEL_SIZE - 1.0))
        .y_label_formatter(&|v| tick(unscale(*v)))
        .draw()
        .map_err(de)?;
    let steps = 128;
    let strip = (0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            viridis((k as f64 + 0.5) / steps as f64).filled(),
        )
    });
    bar.draw_series(strip).map_err(de)?;
    Ok(())
}
