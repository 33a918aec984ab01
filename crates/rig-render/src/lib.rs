//! Headless software rendering for `rig-inspect --png`: no GPU, no system libraries.
//!
//! Orthographic views framed on a bounding box; triangles are rasterised with a z-buffer
//! and flat two-sided Lambert shading; lines and discs are drawn anti-aliased by coverage
//! (distance to the segment or centre), on top of the shaded geometry. Layers are drawn
//! in order, so a translucent layer is a silhouette blended over what is below. Output is
//! deterministic: the same scene gives the same bytes.

mod png;

pub use png::encode_rgb;
use rig_geom::{cross, dot, norm, sub, Aabb, Real, Vec3};

/// An sRGB colour, 0..=1 per channel.
pub type Rgb = [f32; 3];

/// Which way the camera looks, for a model whose up axis is `up`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    Front,
    Side,
    Top,
    Iso,
}

impl View {
    pub fn parse(s: &str) -> Option<View> {
        Some(match s {
            "front" => View::Front,
            "side" => View::Side,
            "top" => View::Top,
            "iso" => View::Iso,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            View::Front => "front",
            View::Side => "side",
            View::Top => "top",
            View::Iso => "iso",
        }
    }
}

/// The model's up axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Up {
    Y,
    Z,
}

/// Camera basis: `right`, `up` on screen, `toward` the viewer.
#[derive(Debug, Clone, Copy)]
struct Basis {
    right: Vec3,
    up: Vec3,
    toward: Vec3,
}

fn normalize(v: Vec3) -> Vec3 {
    let l = norm(v);
    [v[0] / l, v[1] / l, v[2] / l]
}

fn basis(view: View, up: Up) -> Basis {
    // Work in a Y-up frame, then map to the model's axes.
    let (right, upv, toward): (Vec3, Vec3, Vec3) = match view {
        View::Front => ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        View::Side => ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
        View::Top => ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
        View::Iso => {
            let toward = normalize([1.0, 0.8, 1.0]);
            let right = normalize(cross([0.0, 1.0, 0.0], toward));
            (right, cross(toward, right), toward)
        }
    };
    // Y-up (x, y, z) -> Z-up (x, -z, y): the model's z is up, its -y faces the viewer.
    let map = |v: Vec3| match up {
        Up::Y => v,
        Up::Z => [v[0], -v[2], v[1]],
    };
    Basis { right: map(right), up: map(upv), toward: map(toward) }
}

/// One thing to draw.
#[derive(Debug, Clone)]
pub enum Layer<'a> {
    /// Shaded triangles; `alpha < 1` blends a silhouette over what is below (no depth).
    Mesh { positions: &'a [Vec3], triangles: &'a [[u32; 3]], color: Rgb, alpha: f32 },
    /// Like `Mesh`, each triangle in the colour of its first corner (`colors` per vertex).
    ColoredMesh { positions: &'a [Vec3], triangles: &'a [[u32; 3]], colors: &'a [Rgb], alpha: f32 },
    /// Anti-aliased segments of `width` pixels, drawn on top.
    Lines { positions: &'a [Vec3], segments: &'a [[u32; 2]], color: Rgb, width: f32 },
    /// Filled discs of `radius` pixels, drawn on top.
    Points { positions: &'a [Vec3], indices: Option<&'a [u32]>, color: Rgb, radius: f32 },
}

/// An RGB image in linear floats.
#[derive(Debug, Clone)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pixels: Vec<Rgb>,
}

impl Image {
    pub fn new(width: u32, height: u32, background: Rgb) -> Image {
        Image { width, height, pixels: vec![background; width as usize * height as usize] }
    }

    fn blend(&mut self, x: i64, y: i64, c: Rgb, a: f32) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 || a <= 0.0 {
            return;
        }
        let p = &mut self.pixels[y as usize * self.width as usize + x as usize];
        let a = a.min(1.0);
        for k in 0..3 {
            p[k] = p[k] * (1.0 - a) + c[k] * a;
        }
    }

    /// Copies `other` into this image at `(x0, y0)`.
    pub fn paste(&mut self, other: &Image, x0: u32, y0: u32) {
        for y in 0..other.height {
            for x in 0..other.width {
                let (tx, ty) = (x0 + x, y0 + y);
                if tx < self.width && ty < self.height {
                    self.pixels[(ty * self.width + tx) as usize] =
                        other.pixels[(y * other.width + x) as usize];
                }
            }
        }
    }

    /// 8-bit RGB bytes, rows top to bottom.
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| p.map(|c| (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8))
            .collect()
    }

    pub fn to_png(&self) -> Vec<u8> {
        encode_rgb(self.width, self.height, &self.to_rgb8())
    }
}

/// Projection of one view into a `w × h` viewport framed on `bbox`.
#[derive(Debug, Clone, Copy)]
struct Projector {
    b: Basis,
    center: Vec3,
    scale: Real,
    w: Real,
    h: Real,
}

impl Projector {
    fn new(view: View, up: Up, bbox: &Aabb, w: u32, h: u32) -> Projector {
        let b = basis(view, up);
        let center = bbox.center();
        // Extent of the box's corners on screen.
        let (mut ex, mut ey) = (0.0f64, 0.0f64);
        for i in 0..8 {
            let c = [
                if i & 1 == 0 { bbox.min[0] } else { bbox.max[0] },
                if i & 2 == 0 { bbox.min[1] } else { bbox.max[1] },
                if i & 4 == 0 { bbox.min[2] } else { bbox.max[2] },
            ];
            let d = sub(c, center);
            ex = ex.max(dot(d, b.right).abs());
            ey = ey.max(dot(d, b.up).abs());
        }
        let margin = 0.92;
        let scale =
            margin * (w as Real / (2.0 * ex.max(1e-12))).min(h as Real / (2.0 * ey.max(1e-12)));
        Projector { b, center, scale, w: w as Real, h: h as Real }
    }

    /// Pixel x, pixel y (down), depth (larger = nearer).
    fn project(&self, p: Vec3) -> [Real; 3] {
        let d = sub(p, self.center);
        [
            self.w * 0.5 + dot(d, self.b.right) * self.scale,
            self.h * 0.5 - dot(d, self.b.up) * self.scale,
            dot(d, self.b.toward),
        ]
    }
}

/// The direction from the model toward the camera of `view` (model axes).
pub fn camera_toward(view: View, up: Up) -> Vec3 {
    basis(view, up).toward
}

/// Renders `layers` in one view into a new `w × h` image.
pub fn render(layers: &[Layer<'_>], bbox: &Aabb, view: View, up: Up, w: u32, h: u32) -> Image {
    let mut img = Image::new(w, h, [1.0, 1.0, 1.0]);
    let pr = Projector::new(view, up, bbox, w, h);
    let light = normalize([0.35, 0.6, 1.0]);
    let light = [
        light[0] * pr.b.right[0] + light[1] * pr.b.up[0] + light[2] * pr.b.toward[0],
        light[0] * pr.b.right[1] + light[1] * pr.b.up[1] + light[2] * pr.b.toward[1],
        light[0] * pr.b.right[2] + light[1] * pr.b.up[2] + light[2] * pr.b.toward[2],
    ];
    for layer in layers {
        match *layer {
            Layer::Mesh { positions, triangles, color, alpha } => {
                draw_mesh(&mut img, &pr, light, positions, triangles, &|_| color, alpha)
            }
            Layer::ColoredMesh { positions, triangles, colors, alpha } => draw_mesh(
                &mut img,
                &pr,
                light,
                positions,
                triangles,
                &|f| colors[triangles[f][0] as usize],
                alpha,
            ),
            Layer::Lines { positions, segments, color, width } => {
                let pts: Vec<[Real; 3]> = positions.iter().map(|&p| pr.project(p)).collect();
                for s in segments {
                    let (a, b) = (pts[s[0] as usize], pts[s[1] as usize]);
                    draw_segment(&mut img, [a[0], a[1]], [b[0], b[1]], width as Real, color);
                }
            }
            Layer::Points { positions, indices, color, radius } => {
                let mut disc = |p: Vec3| {
                    let q = pr.project(p);
                    draw_disc(&mut img, [q[0], q[1]], radius as Real, color);
                };
                match indices {
                    Some(ix) => ix.iter().for_each(|&i| disc(positions[i as usize])),
                    None => positions.iter().for_each(|&p| disc(p)),
                }
            }
        }
    }
    img
}

fn draw_mesh(
    img: &mut Image,
    pr: &Projector,
    light: Vec3,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    face_color: &dyn Fn(usize) -> Rgb,
    alpha: f32,
) {
    let (w, h) = (img.width as usize, img.height as usize);
    let pts: Vec<[Real; 3]> = positions.iter().map(|&p| pr.project(p)).collect();
    let mut depth = vec![Real::NEG_INFINITY; w * h];
    let mut shade = vec![f32::NAN; w * h];
    let mut face = vec![0u32; w * h];
    for (fi, t) in triangles.iter().enumerate() {
        let [a, b, c] = t.map(|i| pts[i as usize]);
        let n = rig_geom::triangle_normal(
            positions[t[0] as usize],
            positions[t[1] as usize],
            positions[t[2] as usize],
        );
        let ln = norm(n);
        let lambert = if ln > 0.0 { (dot(n, light) / ln).abs() as f32 } else { 0.5 };
        let s = 0.25 + 0.75 * lambert;
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        if area == 0.0 {
            continue;
        }
        let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0) as usize;
        let x1 = (a[0].max(b[0]).max(c[0]).ceil() as i64).min(w as i64 - 1);
        let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0) as usize;
        let y1 = (a[1].max(b[1]).max(c[1]).ceil() as i64).min(h as i64 - 1);
        if x1 < 0 || y1 < 0 {
            continue;
        }
        for y in y0..=y1 as usize {
            let py = y as Real + 0.5;
            for x in x0..=x1 as usize {
                let px = x as Real + 0.5;
                let w0 = ((b[0] - px) * (c[1] - py) - (c[0] - px) * (b[1] - py)) / area;
                let w1 = ((c[0] - px) * (a[1] - py) - (a[0] - px) * (c[1] - py)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * a[2] + w1 * b[2] + w2 * c[2];
                let k = y * w + x;
                if z > depth[k] {
                    depth[k] = z;
                    shade[k] = s;
                    face[k] = fi as u32;
                }
            }
        }
    }
    for (k, &s) in shade.iter().enumerate() {
        if !s.is_nan() {
            let color = face_color(face[k] as usize);
            let c = [color[0] * s, color[1] * s, color[2] * s];
            img.blend((k % w) as i64, (k / w) as i64, c, alpha);
        }
    }
}

fn draw_segment(img: &mut Image, a: [Real; 2], b: [Real; 2], width: Real, color: Rgb) {
    let r = width * 0.5;
    let x0 = (a[0].min(b[0]) - r - 1.0).floor() as i64;
    let x1 = (a[0].max(b[0]) + r + 1.0).ceil() as i64;
    let y0 = (a[1].min(b[1]) - r - 1.0).floor() as i64;
    let y1 = (a[1].max(b[1]) + r + 1.0).ceil() as i64;
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    for y in y0.max(0)..=y1.min(img.height as i64 - 1) {
        for x in x0.max(0)..=x1.min(img.width as i64 - 1) {
            let p = [x as Real + 0.5 - a[0], y as Real + 0.5 - a[1]];
            let t =
                if len2 > 0.0 { ((p[0] * d[0] + p[1] * d[1]) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let q = [p[0] - t * d[0], p[1] - t * d[1]];
            let dist = (q[0] * q[0] + q[1] * q[1]).sqrt();
            let cov = (r + 0.5 - dist).clamp(0.0, 1.0) as f32;
            img.blend(x, y, color, cov);
        }
    }
}

fn draw_disc(img: &mut Image, c: [Real; 2], r: Real, color: Rgb) {
    draw_segment(img, c, c, 2.0 * r, color);
}

/// A deterministic, well-spread colour for index `k` (golden-angle hues).
pub fn palette(k: usize) -> Rgb {
    let h = (k as f64 * 0.618_033_988_749_895).fract() * 6.0;
    let (s, v) = (0.55, 0.95);
    let c = v * s;
    let x = c * (1.0 - ((h % 2.0) - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [(r + m) as f32, (g + m) as f32, (b + m) as f32]
}

/// A 2×2 contact sheet of the four views, each `size/2` square.
pub fn contact_sheet(layers: &[Layer<'_>], bbox: &Aabb, up: Up, size: u32) -> Image {
    let half = size / 2;
    let mut sheet = Image::new(size, size, [1.0, 1.0, 1.0]);
    for (k, view) in [View::Front, View::Side, View::Top, View::Iso].into_iter().enumerate() {
        let img = render(layers, bbox, view, up, half, half);
        sheet.paste(&img, (k as u32 % 2) * half, (k as u32 / 2) * half);
    }
    // Thin separators.
    for i in 0..size {
        for (x, y) in [(half, i), (i, half)] {
            sheet.blend(x as i64, y as i64, [0.8, 0.8, 0.8], 1.0);
        }
    }
    sheet
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_covers_the_middle_and_not_the_corner() {
        let p = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
        let t = [[0, 1, 2]];
        let bbox = Aabb::of_points(&p);
        let img = render(
            &[Layer::Mesh { positions: &p, triangles: &t, color: [1.0, 0.0, 0.0], alpha: 1.0 }],
            &bbox,
            View::Front,
            Up::Y,
            64,
            64,
        );
        let px = |x: usize, y: usize| img.pixels[y * 64 + x];
        assert!(px(32, 40)[1] < 0.5, "centre should be red-ish: {:?}", px(32, 40));
        assert_eq!(px(1, 1), [1.0, 1.0, 1.0]);
    }

    #[test]
    fn rendering_is_deterministic() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.3], [0.0, 1.0, 0.6], [0.4, 0.4, 1.0]];
        let t = [[0, 1, 2], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
        let seg = [[0, 3]];
        let bbox = Aabb::of_points(&p);
        let layers = [
            Layer::Mesh { positions: &p, triangles: &t, color: [0.6, 0.7, 0.9], alpha: 1.0 },
            Layer::Lines { positions: &p, segments: &seg, color: [1.0, 0.0, 0.0], width: 2.0 },
        ];
        let a = contact_sheet(&layers, &bbox, Up::Y, 128).to_png();
        let b = contact_sheet(&layers, &bbox, Up::Y, 128).to_png();
        assert_eq!(a, b);
    }
}
