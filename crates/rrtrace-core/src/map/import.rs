//! Maps from other tools, read into a [`OccupancyGrid`] and written out as an ordinary map
//! text (`[grid]` section): the text is what recordings embed, so an imported map replays
//! like any other.
//!
//! - **ROS map_server** (`.yaml` + PGM or PNG image): `image`, `resolution`, `origin`,
//!   `negate`, `occupied_thresh`, `free_thresh`, `mode` (`trinary`, `scale`, `raw`), read as
//!   map_server reads them: a pixel's channels are averaged (alpha too in trinary mode, as
//!   map_server does), `p = (255 - avg) / 255` (`avg` itself with `negate: 1`), `p >
//!   occupied_thresh` occupied, `p < free_thresh` free, between the two unknown. A planner
//!   may only use cells known to be free: unknown and partly occupied cells (`scale` mode)
//!   are blocked. In `raw` mode the pixel value is the occupancy in percent, free below
//!   `free_thresh * 100`. The image's top row is the map's top; `origin` is the lower-left
//!   corner of the bottom-left pixel. A rotated origin (yaw ≠ 0) is refused.
//! - **MovingAI** grid maps (`.map`, `type octile`): `.`, `G` and `S` are passable; `@`, `O`,
//!   `T` and `W` are not. Cells are 1 x 1 with the origin at (0, 0); MovingAI's row 0 is
//!   the top, so cell `(x, y)` has its centre at world `(x + 0.5, height - y - 0.5)`.

use super::grid::OccupancyGrid;
use super::MapError;
use std::path::Path;

/// What a map file is, by its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapFormat {
    /// rrtrace's own TOML.
    Toml,
    /// A ROS map_server YAML file with its image.
    RosYaml,
    /// A MovingAI `.map` grid.
    MovingAi,
}

impl MapFormat {
    /// The format `path`'s extension names (TOML for anything else).
    pub fn of(path: &Path) -> Self {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("yaml" | "yml") => MapFormat::RosYaml,
            Some("map") => MapFormat::MovingAi,
            _ => MapFormat::Toml,
        }
    }

    /// How messages name the format.
    pub fn describe(self) -> &'static str {
        match self {
            MapFormat::Toml => "rrtrace TOML map",
            MapFormat::RosYaml => "ROS map_server map",
            MapFormat::MovingAi => "MovingAI grid map",
        }
    }
}

/// A grid read from another tool's file, with a note of where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedGrid {
    /// The cells.
    pub grid: OccupancyGrid,
    /// The map's name (the file's stem).
    pub name: String,
    /// Comment lines saying what was read and how (written at the top of the map text).
    pub provenance: Vec<String>,
}

impl ImportedGrid {
    /// The map text of this grid with `start` and `goal` (the map's goal tolerance stays the default; `--goal-tol` sets it).
    pub fn to_map_text(&self, start: &[f64], goal: &[f64]) -> String {
        let b = self.grid.bounds();
        let list = |q: &[f64]| q.iter().map(|c| format!("{c:?}")).collect::<Vec<_>>().join(", ");
        let mut s = String::new();
        for line in &self.provenance {
            s.push_str("# ");
            s.push_str(line);
            s.push('\n');
        }
        s.push_str(&format!(
            "name = {}\nbounds = {{ min = [{:?}, {:?}], max = [{:?}, {:?}] }}\nstart = [{}]\ngoal = [{}]\n\n",
            toml_string(&self.name),
            b.min[0],
            b.min[1],
            b.max[0],
            b.max[1],
            list(start),
            list(goal)
        ));
        s.push_str(&self.grid.to_toml());
        s
    }
}

fn toml_string(s: &str) -> String {
    // A TOML basic string is a JSON string without the escapes TOML lacks; names are plain.
    serde_json::Value::String(s.to_string()).to_string()
}

fn stem(path: &Path) -> String {
    path.file_stem().map_or("map".into(), |s| s.to_string_lossy().into_owned())
}

fn invalid(path: &Path, line: usize, column: usize, field: &str, message: impl Into<String>) -> MapError {
    MapError::Invalid {
        path: path.display().to_string(),
        line,
        column,
        field: field.to_string(),
        message: message.into(),
    }
}

fn format_error(path: &Path, message: impl Into<String>) -> MapError {
    MapError::Format { path: path.display().to_string(), message: message.into() }
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, MapError> {
    std::fs::read(path).map_err(|error| MapError::Io { path: path.display().to_string(), error })
}

// ---------------------------------------------------------------- MovingAI

/// Whether a MovingAI terrain character is passable (for octile maps).
pub fn movingai_passable(ch: u8) -> Option<bool> {
    match ch {
        b'.' | b'G' | b'S' => Some(true),
        b'@' | b'O' | b'T' | b'W' => Some(false),
        _ => None,
    }
}

/// Reads a MovingAI `.map` file.
pub fn read_movingai(path: &Path) -> Result<ImportedGrid, MapError> {
    let bytes = read_bytes(path)?;
    let grid = parse_movingai(&bytes, path)?;
    Ok(ImportedGrid {
        provenance: vec![
            format!("Imported from the MovingAI grid map `{}`", path.display()),
            format!(
                "({} x {} cells of 1 x 1; '.', 'G', 'S' passable; MovingAI cell (x, y) is world (x + 0.5, {} - y - 0.5)).",
                grid.cols, grid.rows, grid.rows
            ),
        ],
        name: stem(path),
        grid,
    })
}

/// Parses the text of a MovingAI `.map` file; `path` names it in errors.
pub fn parse_movingai(bytes: &[u8], path: &Path) -> Result<OccupancyGrid, MapError> {
    // Trailing blank lines end the file; blank lines among the rows are errors.
    let end = bytes.iter().rposition(|b| !b.is_ascii_whitespace()).map_or(0, |i| i + 1);
    let mut lines = bytes[..end].split(|b| *b == b'\n').map(|l| l.strip_suffix(b"\r").unwrap_or(l)).enumerate();
    let (mut height, mut width) = (None, None);
    loop {
        let Some((i, line)) = lines.next() else {
            return Err(invalid(
                path,
                1,
                1,
                "map",
                "no `map` line: the header is `type octile`, `height H`, `width W`, `map`",
            ));
        };
        let text = String::from_utf8_lossy(line);
        let mut words = text.split_whitespace();
        match (words.next(), words.next()) {
            (None, _) => continue,
            (Some("map"), None) => break,
            (Some("type"), Some(kind)) => {
                if kind != "octile" {
                    return Err(invalid(path, i + 1, 6, "type", format!("`{kind}`: only `octile` maps are read")));
                }
            }
            (Some(key @ ("height" | "width")), Some(value)) => {
                let n: usize = value.parse().ok().filter(|n| *n > 0).ok_or_else(|| {
                    invalid(path, i + 1, key.len() + 2, key, format!("must be a whole number > 0, got `{value}`"))
                })?;
                if key == "height" {
                    height = Some(n);
                } else {
                    width = Some(n);
                }
            }
            (Some(other), _) => {
                return Err(invalid(path, i + 1, 1, other, "unknown header line (expected type, height, width, map)"))
            }
        }
    }
    let (Some(rows), Some(cols)) = (height, width) else {
        return Err(invalid(path, 1, 1, if height.is_none() { "height" } else { "width" }, "missing from the header"));
    };
    if cols.saturating_mul(rows) > super::grid::MAX_GRID_CELLS {
        return Err(invalid(
            path,
            1,
            1,
            "height",
            format!("{cols} x {rows} cells; at most {}", super::grid::MAX_GRID_CELLS),
        ));
    }
    // The cells are read row by row as they come: the grid grows with the file, not with the
    // header's numbers.
    let mut top_down: Vec<bool> = Vec::new();
    let mut read = 0;
    for (i, line) in lines.by_ref() {
        if read == rows {
            if line.iter().any(|b| !b.is_ascii_whitespace()) {
                return Err(invalid(path, i + 1, 1, "map", format!("more than the {rows} rows the header says")));
            }
            continue;
        }
        if line.len() != cols {
            return Err(invalid(
                path,
                i + 1,
                1,
                "map",
                format!("row {read} has {} cells, the header says {cols}", line.len()),
            ));
        }
        for (c, ch) in line.iter().enumerate() {
            match movingai_passable(*ch) {
                Some(free) => top_down.push(!free),
                None => {
                    return Err(invalid(
                        path,
                        i + 1,
                        c + 1,
                        "map",
                        format!("{:?} is not a MovingAI terrain ('.', 'G', 'S', '@', 'O', 'T', 'W')", *ch as char),
                    ))
                }
            }
        }
        read += 1;
    }
    if read < rows {
        return Err(invalid(path, 1, 1, "height", format!("the header says {rows} rows, the file has {read}")));
    }
    let mut grid = OccupancyGrid::free([0.0, 0.0], 1.0, cols, rows);
    for (k, blocked) in top_down.into_iter().enumerate() {
        let (y, x) = (k / cols, k % cols);
        grid.blocked[(rows - 1 - y) * cols + x] = blocked;
    }
    Ok(grid)
}

/// MovingAI cell `(x, y)` (row 0 at the top) as a world point (its centre) on a map of
/// `height` rows.
pub fn movingai_to_world(x: u32, y: u32, height: usize) -> [f64; 2] {
    [x as f64 + 0.5, height as f64 - y as f64 - 0.5]
}

/// One problem of a MovingAI scenario file (`.scen`, version 1).
#[derive(Debug, Clone, PartialEq)]
pub struct ScenProblem {
    /// 1-based line in the scenario file.
    pub line: usize,
    /// The benchmark's bucket (optimal length / 4, rounded down).
    pub bucket: u32,
    /// The map file, as the scenario names it.
    pub map: String,
    /// The map's width and height, as the scenario states them.
    pub size: [usize; 2],
    /// Start cell `(x, y)`, row 0 at the top.
    pub start: [u32; 2],
    /// Goal cell.
    pub goal: [u32; 2],
    /// The optimal octile length (8-connected, diagonal sqrt 2, no corner cutting).
    pub optimal: f64,
}

/// Parses a MovingAI scenario file: an optional `version 1` line, then one problem a line
/// (`bucket map width height start_x start_y goal_x goal_y optimal`, tab-separated).
pub fn parse_scen(text: &str, path: &Path) -> Result<Vec<ScenProblem>, MapError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() || (i == 0 && line.trim_start().starts_with("version")) {
            continue;
        }
        // Tab-separated (a map name may hold spaces); whitespace when there is no tab.
        let fields: Vec<&str> =
            if line.contains('\t') { line.split('\t').collect() } else { line.split_whitespace().collect() };
        if fields.len() != 9 {
            return Err(invalid(
                path,
                i + 1,
                1,
                "scenario",
                format!(
                    "{} fields; a problem has 9 (bucket, map, width, height, start x, y, goal x, y, optimal)",
                    fields.len()
                ),
            ));
        }
        let whole = |k: usize, name: &str| -> Result<u32, MapError> {
            fields[k].trim().parse::<u32>().map_err(|_| {
                invalid(path, i + 1, 1, name, format!("must be a whole number, got `{}`", fields[k].trim()))
            })
        };
        let optimal = fields[8].trim().parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0).ok_or_else(|| {
            invalid(path, i + 1, 1, "optimal", format!("must be a number >= 0, got `{}`", fields[8].trim()))
        })?;
        out.push(ScenProblem {
            line: i + 1,
            bucket: whole(0, "bucket")?,
            map: fields[1].trim().to_string(),
            size: [whole(2, "width")? as usize, whole(3, "height")? as usize],
            start: [whole(4, "start x")?, whole(5, "start y")?],
            goal: [whole(6, "goal x")?, whole(7, "goal y")?],
            optimal,
        });
    }
    Ok(out)
}

/// The map file a scenario names: beside the scenario file, by its path, else by its file name.
pub fn scen_map_path(scen: &Path, map: &str) -> std::path::PathBuf {
    let dir = scen.parent().unwrap_or(Path::new(""));
    let full = dir.join(map);
    match Path::new(map).file_name() {
        Some(name) if !full.exists() => dir.join(name),
        _ => full,
    }
}

// ---------------------------------------------------------------- ROS map_server

/// How map_server turns pixel values into occupancy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RosMode {
    /// Occupied, free or unknown.
    Trinary,
    /// Occupied, free, or a graded occupancy between them.
    Scale,
    /// The pixel value is the occupancy in percent.
    Raw,
}

/// The fields of a map_server YAML file.
#[derive(Debug, Clone, PartialEq)]
pub struct RosMapYaml {
    /// The image file, relative to the YAML file's folder.
    pub image: String,
    /// Metres a pixel.
    pub resolution: f64,
    /// Lower-left pixel's corner and yaw.
    pub origin: [f64; 3],
    /// Whether white means occupied.
    pub negate: bool,
    /// Occupancy probability above which a cell is occupied.
    pub occupied_thresh: f64,
    /// Occupancy probability below which a cell is free.
    pub free_thresh: f64,
    /// Pixel interpretation.
    pub mode: RosMode,
}

/// One scalar or flow sequence of a flat YAML mapping, with its 1-based line and column.
struct YamlValue {
    text: String,
    line: usize,
    column: usize,
}

/// Reads the flat `key: value` mapping a map_server file is: comments, quoted or plain
/// scalars and `[a, b, c]` sequences. Anything nested is refused with its line: the format
/// has no nesting, and a clear refusal beats a guess.
fn parse_flat_yaml(text: &str, path: &Path) -> Result<Vec<(String, YamlValue)>, MapError> {
    let mut out: Vec<(String, YamlValue)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = strip_comment(raw);
        let trimmed = line.trim_end();
        if trimmed.trim().is_empty() || trimmed == "---" || trimmed == "..." {
            continue;
        }
        if trimmed.starts_with([' ', '\t']) || trimmed.starts_with('-') {
            return Err(invalid(path, i + 1, 1, "yaml", "nested or list entries are not part of a map_server file"));
        }
        let Some(colon) = trimmed.find(':') else {
            return Err(invalid(path, i + 1, 1, "yaml", "expected `key: value`"));
        };
        let key = trimmed[..colon].trim().trim_matches(|c| c == '"' || c == '\'').to_string();
        let value = trimmed[colon + 1..].trim();
        let column = colon + 2 + (trimmed[colon + 1..].len() - trimmed[colon + 1..].trim_start().len());
        if value.is_empty() {
            return Err(invalid(path, i + 1, column, &key, "has no value (nested mappings are not read)"));
        }
        if out.iter().any(|(k, _)| *k == key) {
            return Err(invalid(path, i + 1, 1, &key, "given twice"));
        }
        let unquoted = match value.as_bytes()[0] {
            q @ (b'"' | b'\'') => {
                let end = value[1..]
                    .find(q as char)
                    .ok_or_else(|| invalid(path, i + 1, column, &key, "unterminated quoted string"))?;
                value[1..=end].to_string()
            }
            _ => value.to_string(),
        };
        out.push((key, YamlValue { text: unquoted, line: i + 1, column }));
    }
    Ok(out)
}

/// `line` without a `#` comment (one at the start or after whitespace, outside quotes).
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    let mut prev_space = true;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '#') if prev_space => return &line[..i],
            _ => {}
        }
        prev_space = c.is_whitespace();
    }
    line
}

/// Parses a map_server YAML text.
pub fn parse_ros_yaml(text: &str, path: &Path) -> Result<RosMapYaml, MapError> {
    let fields = parse_flat_yaml(text, path)?;
    let get = |key: &str| fields.iter().find(|(k, _)| k == key).map(|(_, v)| v);
    let need = |key: &str| {
        get(key).ok_or_else(|| invalid(path, 1, 1, key, "missing (map_server needs image, resolution and origin)"))
    };
    let number =
        |v: &YamlValue, key: &str| -> Result<f64, MapError> {
            v.text.trim().parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| {
                invalid(path, v.line, v.column, key, format!("must be a finite number, got `{}`", v.text))
            })
        };
    let image = need("image")?.text.clone();
    if image.trim().is_empty() {
        let v = need("image")?;
        return Err(invalid(path, v.line, v.column, "image", "must name the image file"));
    }
    let r = need("resolution")?;
    let resolution = number(r, "resolution")?;
    if resolution <= 0.0 {
        return Err(invalid(path, r.line, r.column, "resolution", format!("must be > 0, got {resolution}")));
    }
    let o = need("origin")?;
    let inner = o.text.trim().strip_prefix('[').and_then(|s| s.strip_suffix(']')).ok_or_else(|| {
        invalid(path, o.line, o.column, "origin", format!("must be a sequence [x, y, yaw], got `{}`", o.text))
    })?;
    let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
    let coords: Vec<f64> =
        parts.iter().map(|p| p.parse::<f64>().ok().filter(|x| x.is_finite())).collect::<Option<_>>().ok_or_else(
            || invalid(path, o.line, o.column, "origin", format!("must hold three finite numbers, got `{}`", o.text)),
        )?;
    let origin: [f64; 3] = coords.as_slice().try_into().map_err(|_| {
        invalid(path, o.line, o.column, "origin", format!("must be [x, y, yaw] (3 numbers), got {}", coords.len()))
    })?;
    if origin[..2].iter().any(|c| c.abs() > super::MAX_COORDINATE) {
        return Err(invalid(path, o.line, o.column, "origin", "coordinates beyond the largest accepted"));
    }
    if origin[2] != 0.0 {
        return Err(invalid(
            path,
            o.line,
            o.column,
            "origin",
            format!("yaw {} is not 0: rotated maps are not read (rrtrace's grids are axis-aligned)", origin[2]),
        ));
    }
    let negate = match get("negate") {
        None => false,
        Some(v) => match v.text.trim() {
            "0" | "false" | "False" => false,
            "1" | "true" | "True" => true,
            other => return Err(invalid(path, v.line, v.column, "negate", format!("must be 0 or 1, got `{other}`"))),
        },
    };
    let thresh = |key: &str, default: f64| -> Result<(f64, usize, usize), MapError> {
        match get(key) {
            None => Ok((default, 1, 1)),
            Some(v) => {
                let x = number(v, key)?;
                if !(0.0..=1.0).contains(&x) {
                    return Err(invalid(path, v.line, v.column, key, format!("must lie in [0, 1], got {x}")));
                }
                Ok((x, v.line, v.column))
            }
        }
    };
    let (occupied_thresh, ..) = thresh("occupied_thresh", 0.65)?;
    let (free_thresh, fl, fc) = thresh("free_thresh", 0.196)?;
    if free_thresh > occupied_thresh {
        return Err(invalid(
            path,
            fl,
            fc,
            "free_thresh",
            format!("{free_thresh} is above occupied_thresh {occupied_thresh}"),
        ));
    }
    let mode = match get("mode") {
        None => RosMode::Trinary,
        Some(v) => match v.text.trim() {
            "trinary" => RosMode::Trinary,
            "scale" => RosMode::Scale,
            "raw" => RosMode::Raw,
            other => {
                return Err(invalid(path, v.line, v.column, "mode", format!("`{other}`: one of trinary, scale, raw")))
            }
        },
    };
    Ok(RosMapYaml { image, resolution, origin, negate, occupied_thresh, free_thresh, mode })
}

/// A decoded image: `channels` 8-bit samples a pixel, rows top first; `alpha` when the last
/// channel is alpha.
#[derive(Debug)]
struct Image {
    width: usize,
    height: usize,
    channels: usize,
    alpha: bool,
    samples: Vec<u8>,
}

/// Reads a binary (`P5`) or plain (`P2`) PGM image; 16-bit and other maximum values are
/// scaled to 0..=255.
fn decode_pgm(bytes: &[u8], path: &Path) -> Result<Image, MapError> {
    let mut pos = 0;
    let token = |pos: &mut usize| -> Option<String> {
        loop {
            while *pos < bytes.len() && bytes[*pos].is_ascii_whitespace() {
                *pos += 1;
            }
            if *pos < bytes.len() && bytes[*pos] == b'#' {
                while *pos < bytes.len() && bytes[*pos] != b'\n' {
                    *pos += 1;
                }
                continue;
            }
            break;
        }
        let start = *pos;
        while *pos < bytes.len() && !bytes[*pos].is_ascii_whitespace() && bytes[*pos] != b'#' {
            *pos += 1;
        }
        (*pos > start).then(|| String::from_utf8_lossy(&bytes[start..*pos]).into_owned())
    };
    let magic = token(&mut pos).unwrap_or_default();
    if magic != "P5" && magic != "P2" {
        return Err(format_error(path, format!("not a PGM image (magic `{magic}`, expected P5 or P2)")));
    }
    let mut header = [0usize; 3];
    for (k, name) in ["width", "height", "maximum value"].iter().enumerate() {
        header[k] = token(&mut pos)
            .and_then(|t| t.parse().ok())
            .filter(|n| *n > 0)
            .ok_or_else(|| format_error(path, format!("PGM header: bad or missing {name}")))?;
    }
    let [width, height, maxval] = header;
    if maxval > 65535 {
        return Err(format_error(path, format!("PGM maximum value {maxval} is above 65535")));
    }
    if width.saturating_mul(height) > super::grid::MAX_GRID_CELLS {
        return Err(format_error(
            path,
            format!("{width} x {height} pixels; at most {} cells", super::grid::MAX_GRID_CELLS),
        ));
    }
    let n = width * height;
    let scale = |v: usize| ((v.min(maxval) * 255 + maxval / 2) / maxval) as u8;
    let samples: Vec<u8> = if magic == "P5" {
        pos += 1; // the single whitespace byte after the maximum value
        let per = if maxval < 256 { 1 } else { 2 };
        let data = bytes.get(pos..).unwrap_or_default();
        if data.len() < n * per {
            return Err(format_error(
                path,
                format!("truncated: {width} x {height} pixels need {} bytes, the file has {}", n * per, data.len()),
            ));
        }
        if per == 1 {
            data[..n].iter().map(|&v| scale(v as usize)).collect()
        } else {
            data[..2 * n].chunks_exact(2).map(|b| scale(((b[0] as usize) << 8) | b[1] as usize)).collect()
        }
    } else {
        let mut out = Vec::new();
        while out.len() < n {
            let t = token(&mut pos).ok_or_else(|| {
                format_error(path, format!("truncated: {width} x {height} pixels, the file has {}", out.len()))
            })?;
            let v: usize =
                t.parse().map_err(|_| format_error(path, format!("pixel {}: `{t}` is not a number", out.len())))?;
            out.push(scale(v));
        }
        out
    };
    Ok(Image { width, height, channels: 1, alpha: false, samples })
}

fn decode_png(bytes: &[u8], path: &Path) -> Result<Image, MapError> {
    let limits = png::Limits { bytes: 4 * super::grid::MAX_GRID_CELLS };
    let mut decoder = png::Decoder::new_with_limits(std::io::Cursor::new(bytes), limits);
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| format_error(path, format!("PNG: {e}")))?;
    let (w, h) = {
        let info = reader.info();
        (info.width as usize, info.height as usize)
    };
    if w.saturating_mul(h) > super::grid::MAX_GRID_CELLS {
        return Err(format_error(path, format!("{w} x {h} pixels; at most {} cells", super::grid::MAX_GRID_CELLS)));
    }
    let size = reader.output_buffer_size().ok_or_else(|| format_error(path, "PNG: image too large"))?;
    // Deflate expands at most 1032 to 1: a header claiming more pixels than the file's bytes
    // can hold is refused before the buffer is allocated.
    if size > bytes.len().saturating_mul(1032).max(1 << 16) {
        return Err(format_error(
            path,
            format!("PNG: {w} x {h} pixels cannot come from {} bytes (truncated or corrupt)", bytes.len()),
        ));
    }
    let mut buf = vec![0; size];
    let frame = reader.next_frame(&mut buf).map_err(|e| format_error(path, format!("PNG: {e}")))?;
    let channels = frame.color_type.samples();
    let alpha = matches!(frame.color_type, png::ColorType::GrayscaleAlpha | png::ColorType::Rgba);
    let mut samples = Vec::with_capacity(w * h * channels);
    for row in buf.chunks(frame.line_size).take(h) {
        samples.extend_from_slice(&row[..w * channels]);
    }
    Ok(Image { width: w, height: h, channels, alpha, samples })
}

/// Reads a ROS map_server map: the YAML file and the image it names.
pub fn read_ros(yaml_path: &Path) -> Result<ImportedGrid, MapError> {
    let text = String::from_utf8(read_bytes(yaml_path)?)
        .map_err(|_| format_error(yaml_path, "not UTF-8 text (a map_server YAML file is text)"))?;
    let yaml = parse_ros_yaml(&text, yaml_path)?;
    let image_path = yaml_path.parent().unwrap_or(Path::new("")).join(&yaml.image);
    let bytes = read_bytes(&image_path)?;
    let (grid, [width, height]) = ros_image_grid(&yaml, &bytes, &image_path)?;
    let mode = match yaml.mode {
        RosMode::Trinary => "trinary",
        RosMode::Scale => "scale",
        RosMode::Raw => "raw",
    };
    Ok(ImportedGrid {
        provenance: vec![
            format!("Imported from the ROS map_server map `{}` (image `{}`,", yaml_path.display(), yaml.image),
            format!(
                "{} x {} pixels, resolution {}, origin [{}, {}], negate {}, occupied_thresh {}, free_thresh {}, mode {mode}).",
                width,
                height,
                yaml.resolution,
                yaml.origin[0],
                yaml.origin[1],
                u8::from(yaml.negate),
                yaml.occupied_thresh,
                yaml.free_thresh
            ),
            "Only cells known to be free are free: unknown and partly occupied ones are blocked.".into(),
        ],
        name: stem(yaml_path),
        grid,
    })
}

/// The grid of a map_server image (PGM or PNG, told by its name or its first bytes) under
/// `yaml`'s thresholds and mode, with the image's width and height.
pub fn ros_image_grid(
    yaml: &RosMapYaml,
    bytes: &[u8],
    image_path: &Path,
) -> Result<(OccupancyGrid, [usize; 2]), MapError> {
    let image = match image_path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("pgm" | "pnm") => decode_pgm(bytes, image_path)?,
        Some("png") => decode_png(bytes, image_path)?,
        _ if bytes.starts_with(b"\x89PNG") => decode_png(bytes, image_path)?,
        _ if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") => decode_pgm(bytes, image_path)?,
        _ => return Err(format_error(image_path, "the image must be PGM or PNG")),
    };
    Ok((ros_grid(yaml, &image), [image.width, image.height]))
}

/// map_server's classification of each pixel; a cell is free only if it is known free.
fn ros_grid(yaml: &RosMapYaml, image: &Image) -> OccupancyGrid {
    let mut grid = OccupancyGrid::free([yaml.origin[0], yaml.origin[1]], yaml.resolution, image.width, image.height);
    // map_server averages the alpha channel too in trinary mode (or when there is none).
    let averaged = if yaml.mode == RosMode::Trinary || !image.alpha { image.channels } else { image.channels - 1 };
    for (k, px) in image.samples.chunks_exact(image.channels).enumerate() {
        let (x, row_from_top) = (k % image.width, k / image.width);
        let sum: f64 = px[..averaged].iter().map(|&s| s as f64).sum();
        let mut avg = sum / averaged as f64;
        if yaml.negate {
            avg = 255.0 - avg;
        }
        let free = match yaml.mode {
            RosMode::Raw => avg < yaml.free_thresh * 100.0,
            RosMode::Trinary | RosMode::Scale => (255.0 - avg) / 255.0 < yaml.free_thresh,
        };
        grid.blocked[(image.height - 1 - row_from_top) * image.width + x] = !free;
    }
    grid
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn movingai_rows_are_flipped_and_terrain_read() {
        let text = b"type octile\nheight 2\nwidth 3\nmap\n.@T\nGS.\n";
        let g = parse_movingai(text, Path::new("t.map")).unwrap();
        assert_eq!((g.cols, g.rows), (3, 2));
        // MovingAI row 0 ".@T" is the top row (grid row 1).
        assert!(!g.is_blocked(0, 1) && g.is_blocked(1, 1) && g.is_blocked(2, 1));
        assert!(!g.is_blocked(0, 0) && !g.is_blocked(1, 0) && !g.is_blocked(2, 0));
        assert_eq!(movingai_to_world(1, 0, 2), [1.5, 1.5]);
    }

    #[test]
    fn movingai_errors_name_line_and_column() {
        let e = parse_movingai(b"type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n", Path::new("t.map")).unwrap_err();
        assert!(e.to_string().starts_with("t.map:6:2:") && e.to_string().contains("'x'"), "{e}");
        let e = parse_movingai(b"type octile\nheight 3\nwidth 3\nmap\n...\n...\n", Path::new("t.map")).unwrap_err();
        assert!(e.to_string().contains("says 3 rows, the file has 2"), "{e}");
        let e = parse_movingai(b"type octile\nheight 1\nwidth 3\nmap\n....\n", Path::new("t.map")).unwrap_err();
        assert!(e.to_string().contains("row 0 has 4 cells"), "{e}");
        let e = parse_movingai(b"type tile\nheight 1\nwidth 3\nmap\n...\n", Path::new("t.map")).unwrap_err();
        assert!(e.to_string().contains("only `octile`"), "{e}");
        // The header's numbers do not size anything before the rows arrive.
        let e = parse_movingai(b"type octile\nheight 4000\nwidth 4000\nmap\n", Path::new("t.map")).unwrap_err();
        assert!(e.to_string().contains("the file has 0"), "{e}");
    }

    #[test]
    fn scenario_lines_are_read_and_bad_ones_named() {
        let p = Path::new("t.scen");
        let probs = parse_scen("version 1\n1\tmaps/a.map\t64\t32\t1\t2\t3\t4\t5.41421356\n", p).unwrap();
        assert_eq!(probs[0].start, [1, 2]);
        assert_eq!(probs[0].size, [64, 32]);
        assert_eq!(probs[0].optimal, 5.41421356);
        let e = parse_scen("version 1\n1\ta.map\t64\t32\t1\t2\t3\n", p).unwrap_err().to_string();
        assert!(e.starts_with("t.scen:2:") && e.contains("7 fields"), "{e}");
        let e = parse_scen("1 a.map 64 32 -1 2 3 4 5\n", p).unwrap_err().to_string();
        assert!(e.contains("start x"), "{e}");
    }

    #[test]
    fn ros_yaml_fields_and_errors() {
        let p = Path::new("m.yaml");
        let y = parse_ros_yaml(
            "image: \"room.pgm\"  # the picture\nresolution: 0.05\norigin: [-1.0, -2.5, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n",
            p,
        )
        .unwrap();
        assert_eq!(y.image, "room.pgm");
        assert_eq!(y.origin, [-1.0, -2.5, 0.0]);
        assert_eq!(y.mode, RosMode::Scale);
        let e = parse_ros_yaml("image: a.pgm\nresolution: -1\norigin: [0, 0, 0]\n", p).unwrap_err().to_string();
        assert!(e.starts_with("m.yaml:2:") && e.contains("resolution"), "{e}");
        let e = parse_ros_yaml("image: a.pgm\nresolution: 1\norigin: [0, 0, 0.5]\n", p).unwrap_err().to_string();
        assert!(e.contains("rotated"), "{e}");
        let e = parse_ros_yaml("image: a.pgm\nresolution: 1\n", p).unwrap_err().to_string();
        assert!(e.contains("`origin`") && e.contains("missing"), "{e}");
        let e = parse_ros_yaml("image: a.pgm\nresolution: 1\norigin:\n  - 0\n", p).unwrap_err().to_string();
        assert!(e.contains("m.yaml:3:"), "{e}");
    }

    #[test]
    fn ros_pixels_classified_as_map_server_does() {
        // 4 x 1: black (occupied), white (free), mid grey (unknown), light grey (p = 0.1, free).
        let pgm = [b"P5\n# c\n4 1\n255\n".as_slice(), &[0u8, 255, 128, 230]].concat();
        let img = decode_pgm(&pgm, Path::new("a.pgm")).unwrap();
        let yaml = RosMapYaml {
            image: "a.pgm".into(),
            resolution: 0.5,
            origin: [0.0, 0.0, 0.0],
            negate: false,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: RosMode::Trinary,
        };
        let g = ros_grid(&yaml, &img);
        assert_eq!(g.blocked, vec![true, false, true, false]);
        let g = ros_grid(&RosMapYaml { negate: true, ..yaml.clone() }, &img);
        assert_eq!(g.blocked, vec![false, true, true, true]);
        let plain = decode_pgm(b"P2 4 1 255 0 255 128 230", Path::new("a.pgm")).unwrap();
        assert_eq!(plain.samples, img.samples);
        let e = decode_pgm(b"P5\n4 2\n255\n\0\0", Path::new("a.pgm")).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
    }
}
