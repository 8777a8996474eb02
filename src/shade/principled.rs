//! The Principled BSDF that Blender's glTF importer builds for a glTF
//! material, as Cycles (Blender 4.x) evaluates it for direct light, and the
//! paper's cos^k lobe as an alternative.
//!
//! Principled, for base colour C, metallic m and roughness ρ (α = ρ²),
//! with μ = N·V (Cycles' `svm/closure.h`, `closure/bsdf_microfacet.h`):
//! - metal, weight m: GGX single scattering times Schlick's Fresnel from
//!   F0 = C (F82 tint with a white tint), times the coloured multiscatter
//!   factor 1 + F_ms (1 − E)/E with F_ss = C + (1 − C)/21;
//! - dielectric specular, weight 1 − m: GGX times the exact Fresnel of the
//!   material's IOR (1.5 without KHR_materials_ior: F0 = 0.04; remapped
//!   onto itself at the default Specular IOR Level), times the multiscatter factor
//!   with F_ss = Kulla and Conty's fit (η − 1)/(4.08567 + 1.00071 η);
//! - Lambert diffuse, weight (1 − m) C (1 − A(μ)), where A is the specular
//!   layer's albedo, E(1 + F_ms (1 − E)/E) · mix(F0, 1, s(ρ, μ)), s the mean
//!   Fresnel interpolation factor over visible-normal samples, tabulated as
//!   Cycles' `ggx_gen_schlick_ior_s` (16³ over ρ, μ and z = F0^¼) and read
//!   trilinearly.
//!
//! Below α² = 1e-7 the lobe is a mirror, which a point light cannot light.

use std::f64::consts::{FRAC_1_PI, PI};

use rayon::prelude::*;

use super::{fresnel, ggx};

/// IOR of every glTF material without KHR_materials_ior (glTF 2.0 spec).
pub const IOR: f64 = 1.5;

/// A material's shading parameters (glTF pbrMetallicRoughness factors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub base_color: [f64; 3],
    pub metallic: f64,
    pub roughness: f64,
    /// Emitted radiance: glTF's emissiveFactor times
    /// KHR_materials_emissive_strength's emissiveStrength (default 1), as
    /// Blender's importer sets the Principled BSDF's emission.
    pub emission: [f64; 3],
    /// Which closure shades the surface.
    pub surface: Surface,
    /// The dielectric layer's index of refraction: KHR_materials_ior's
    /// `ior`, which Blender's importer sets as the Principled BSDF's IOR
    /// ([`IOR`], 1.5, without the extension).
    pub ior: f64,
}

/// Which of Cycles' closures shades a surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Surface {
    /// The Principled BSDF that Blender's glTF importer builds for a glTF
    /// material (every material of the file).
    #[default]
    Principled,
    /// A Diffuse BSDF alone: Lambert, of colour `base_color`, with no
    /// specular layer. Cycles shades a primitive without a material with
    /// its default surface, a Diffuse BSDF of colour 0.8
    /// ([`Material::cycles_default_surface`]).
    Diffuse,
}

impl Default for Material {
    /// glTF's default material: white, fully metallic, fully rough.
    fn default() -> Self {
        Material {
            base_color: [1.0; 3],
            metallic: 1.0,
            roughness: 1.0,
            emission: [0.0; 3],
            surface: Surface::Principled,
            ior: IOR,
        }
    }
}

/// Which BRDF shades faces and fillets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    /// Cycles' Principled BSDF (the default).
    Principled,
    /// The paper's lobe: D = (k + 2)/(2π) cos^k(N·H), G = 1, the material's
    /// Fresnel, f = D F / (4 (N·L)(N·V)); Lambert diffuse weighted by
    /// (1 − m) C (1 − F(μ)).
    Blinn { exponent: f64 },
}

/// Kulla and Conty's fit of the average dielectric Fresnel ∫ 2μ F(μ) dμ
/// (Cycles' `fresnel_dielectric_Fss`).
pub fn dielectric_fss(eta: f64) -> f64 {
    if eta < 1.0 {
        return 0.997118 + eta * (0.1014 - eta * (0.965241 + eta * 0.130607));
    }
    (eta - 1.0) / (4.08567 + 1.00071 * eta)
}

/// The IOR whose normal-incidence reflectance is `f0`.
fn ior_from_f0(f0: f64) -> f64 {
    let s = f0.clamp(0.0, 0.999_999).sqrt();
    (1.0 + s) / (1.0 - s)
}

/// Nodes per axis of the Fresnel-factor table (as Cycles': 16³).
pub const S_SIZE: usize = 16;
/// One z-slice of the Fresnel-factor table, `[ρ index][μ index]`.
pub type Slice = [[f64; S_SIZE]; S_SIZE];

/// One z-slice of the Fresnel-factor table, as stored in
/// `shade::tables` (computed by [`compute_fresnel_slice`]).
fn s_slice(z_index: usize) -> &'static Slice {
    &super::tables::FRESNEL_FACTOR[z_index]
}

/// Compute z-slice `z_index` of the Fresnel-factor table by quadrature,
/// rows in parallel: node (r, m) at ρ = r/15, μ = m/15, z = z_index/15,
/// the IOR whose F0 is z⁴ (ρ, μ and z clamped away from 0 as Cycles'
/// generator does). About 0.05 s of work.
pub fn compute_fresnel_slice(z_index: usize) -> Box<Slice> {
    let n = (S_SIZE - 1) as f64;
    let z = (z_index as f64 / n).clamp(1e-4, 0.99);
    let ior = ior_from_f0(z.powi(4));
    let f0 = fresnel::f0_from_ior(ior);
    let factor = |cos: f64| ((fresnel::dielectric(cos, ior) - f0) / (1.0 - f0)).clamp(0.0, 1.0);
    let mut t = Box::new([[0.0; S_SIZE]; S_SIZE]);
    t.par_iter_mut().enumerate().for_each(|(r, row)| {
        let rough = (r as f64 / n).clamp(1e-4, 1.0);
        let alpha = rough * rough;
        for (m, s) in row.iter_mut().enumerate() {
            let mu = (m as f64 / n).clamp(1e-4, 1.0);
            *s = if alpha * alpha <= 1e-7 {
                factor(mu)
            } else {
                let g1 = 1.0 / (1.0 + ggx::lambda(mu, alpha));
                ggx::half_vector_integral(mu, alpha, |_, oh| g1 * factor(oh))
            }
            .clamp(0.0, 1.0);
        }
    });
    t
}

/// s(ρ, μ, z): the mean of (F(h·o) − F0)/(1 − F0) over visible-normal
/// samples whose reflection stays above the surface, read trilinearly.
pub fn fresnel_factor(mu: f64, alpha: f64, ior: f64) -> f64 {
    let n = (S_SIZE - 1) as f64;
    let coords = |v: f64| {
        let x = v.clamp(0.0, 1.0) * n;
        let i = x.floor().min(n - 1.0);
        (i as usize, x - i)
    };
    let (x0, fx) = coords(alpha.max(0.0).sqrt());
    let (y0, fy) = coords(mu);
    let (z0, fz) = coords(((ior - 1.0) / (ior + 1.0)).abs().sqrt());
    let bilinear = |t: &Slice| {
        let row = |r: usize| t[r][y0] * (1.0 - fy) + t[r][y0 + 1] * fy;
        row(x0) * (1.0 - fx) + row(x0 + 1) * fx
    };
    let a = bilinear(s_slice(z0));
    if fz == 0.0 {
        return a;
    }
    a * (1.0 - fz) + bilinear(s_slice(z0 + 1)) * fz
}

/// The parts of the BSDF that depend only on the material and the view
/// (μ = N·V): set up once per shading point, then evaluated per light.
#[derive(Clone, Copy, Debug)]
pub struct ViewSetup {
    model: Model,
    alpha: f64,
    metallic: f64,
    f0_metal: [f64; 3],
    /// Multiscatter factors of the metal lobe per channel and of the
    /// dielectric lobe.
    metal_ms: [f64; 3],
    dielectric_ms: f64,
    /// The dielectric layer's IOR.
    ior: f64,
    /// Diffuse weight / π per channel.
    diffuse: [f64; 3],
}

impl Material {
    /// What Cycles shades a primitive without a material with. Blender's
    /// glTF importer gives such a primitive an empty material slot (unless
    /// it has vertex colours), and Cycles fills an empty slot with its
    /// default surface: a Diffuse BSDF of colour 0.8, roughness 0
    /// (`ShaderManager::add_default`). Measured: a plane without a material
    /// under a sun renders 0.8/π · E cos θ to within Cycles' noise
    /// (`plugins/blender/measure_cycles.py default-surface`). glTF's own
    /// default material (white metal, roughness 1: [`Material::default`])
    /// is what a glTF viewer shows, and renders very differently.
    pub fn cycles_default_surface() -> Self {
        Material {
            base_color: [0.8; 3],
            metallic: 0.0,
            roughness: 0.0,
            surface: Surface::Diffuse,
            ..Material::default()
        }
    }

    /// GGX α = ρ², with ρ clamped to [0, 1] as Cycles does.
    pub fn alpha(&self) -> f64 {
        let r = self.roughness.clamp(0.0, 1.0);
        r * r
    }

    /// Set up the BSDF for a view at cos θ = `mu` from the normal.
    pub fn setup(&self, model: Model, mu: f64) -> ViewSetup {
        self.prepare(model).setup(mu)
    }

    /// Everything of the BSDF that does not depend on the view, looked up
    /// once: the albedo and Fresnel-factor tables' rows at this roughness
    /// (and IOR), so that [`Prepared::setup`] only interpolates in μ.
    pub fn prepare(&self, model: Model) -> Prepared {
        let alpha = self.alpha();
        let ior = self.ior;
        let n_e = (ggx::TABLE_SIZE - 1) as f64;
        let mut e_row = [0.0; ggx::TABLE_SIZE];
        let mut s_row = [0.0; S_SIZE];
        if model == Model::Principled {
            for (k, e) in e_row.iter_mut().enumerate() {
                *e = ggx::albedo_lookup(k as f64 / n_e, alpha);
            }
            let n_s = (S_SIZE - 1) as f64;
            for (k, v) in s_row.iter_mut().enumerate() {
                *v = fresnel_factor(k as f64 / n_s, alpha, ior);
            }
        }
        let f0_metal = self.base_color.map(|c| c.clamp(0.0, 1.0));
        let e_avg = ggx::average_albedo_lookup(alpha);
        let (metallic, dielectric) = match self.surface {
            Surface::Principled => (self.metallic.clamp(0.0, 1.0), 1.0),
            Surface::Diffuse => (0.0, 0.0),
        };
        Prepared {
            model,
            alpha,
            metallic,
            dielectric,
            f0_metal,
            base: self.base_color.map(|c| c.max(0.0)),
            fms_metal: f0_metal.map(|c| ggx::multiscatter_fms(e_avg, c + (1.0 - c) / 21.0)),
            e_avg,
            roughness_nodes: None,
            fms_dielectric: ggx::multiscatter_fms(e_avg, dielectric_fss(ior)),
            ior,
            e_row: SmoothRow::new(e_row),
            s_row,
        }
    }
}

/// A colour at each of four points: by channel, then point (lane).
pub type ColourLanes = [[f64; 4]; 3];

/// A material prepared for one BSDF model: see [`Material::prepare`].
#[derive(Clone, Debug)]
pub struct Prepared {
    model: Model,
    alpha: f64,
    pub(crate) metallic: f64,
    /// The dielectric layer's IOR.
    pub(crate) ior: f64,
    /// Weight of the dielectric specular layer: 1 for the Principled BSDF,
    /// 0 for a Diffuse BSDF (metallic 0 too), whose Lambert layer then
    /// reflects the whole base colour.
    pub(crate) dielectric: f64,
    pub(crate) f0_metal: [f64; 3],
    base: [f64; 3],
    /// F_ms of the multiscatter factor 1 + F_ms (1 − E)/E, per channel of
    /// the metal and for the dielectric (they do not depend on the view).
    fms_metal: [f64; 3],
    fms_dielectric: f64,
    /// The average albedo E_avg at this α, which `fms_metal` depends on.
    e_avg: f64,
    /// This material at the tables' roughness nodes, for a roughness
    /// texture ([`Prepared::with_roughness_nodes`]).
    roughness_nodes: Option<std::sync::Arc<RoughnessNodes>>,
    /// E(μ) for this α, through its nodes at μ = k/31 (the bilinear
    /// table's values there).
    e_row: SmoothRow<{ ggx::TABLE_SIZE }>,
    /// s(μ) at μ = k/15 for this α and IOR (exact trilinear-table
    /// values), read linearly.
    s_row: [f64; S_SIZE],
}

/// A material prepared at every node of the tables' roughness axes, so
/// that it can be prepared at any roughness (a roughness texture's value)
/// by interpolating between two nodes. The albedo and Fresnel-factor
/// tables are read linearly in ρ = √α between their nodes (ρ = k/31 and
/// k/15; [`ggx::albedo_lookup`], [`fresnel_factor`]) and the spline
/// through a row is linear in the row, so [`RoughnessNodes::prepare`] is
/// [`Material::prepare`] at that roughness, to round-off, at a few dozen
/// operations instead of 48 table reads and a spline.
#[derive(Clone, Debug)]
pub struct RoughnessNodes {
    /// E(μ) rows at ρ = k/31.
    e_rows: Vec<SmoothRow<{ ggx::TABLE_SIZE }>>,
    /// s(μ) rows at ρ = k/15.
    s_rows: Vec<[f64; S_SIZE]>,
}

/// Node index and fraction of ρ on an axis of `n` + 1 nodes k/n, as the
/// tables' lookups split it.
fn roughness_node(rho: f64, n: usize) -> (usize, f64) {
    let n = n as f64;
    let x = rho.clamp(0.0, 1.0) * n;
    let i = x.floor().min(n - 1.0);
    (i as usize, x - i)
}

impl RoughnessNodes {
    /// `material` prepared at the roughness nodes (its other parameters
    /// kept); for the Principled BSDF only (cos^k has no tables).
    pub fn new(material: &Material, model: Model) -> Option<RoughnessNodes> {
        if model != Model::Principled {
            return None;
        }
        let at = |rho: f64| {
            Material {
                roughness: rho,
                ..*material
            }
            .prepare(model)
        };
        let ne = ggx::TABLE_SIZE - 1;
        let ns = S_SIZE - 1;
        Some(RoughnessNodes {
            e_rows: (0..=ne).map(|k| at(k as f64 / ne as f64).e_row).collect(),
            s_rows: (0..=ns).map(|k| at(k as f64 / ns as f64).s_row).collect(),
        })
    }

    /// `material` (of this one's IOR and surface, prepared as `base`) at
    /// its own roughness, base colour and metallic weight.
    pub fn prepare(&self, base: &Prepared, material: &Material) -> Prepared {
        let alpha = material.alpha();
        let rho = alpha.sqrt();
        let (k, f) = roughness_node(rho, ggx::TABLE_SIZE - 1);
        let (j, g) = roughness_node(rho, S_SIZE - 1);
        let (e0, e1) = (&self.e_rows[k], &self.e_rows[k + 1]);
        let e_row = SmoothRow {
            values: std::array::from_fn(|i| e0.values[i] * (1.0 - f) + e1.values[i] * f),
            curvature: std::array::from_fn(|i| e0.curvature[i] * (1.0 - f) + e1.curvature[i] * f),
        };
        let (s0, s1) = (&self.s_rows[j], &self.s_rows[j + 1]);
        let s_row = std::array::from_fn(|i| s0[i] * (1.0 - g) + s1[i] * g);
        let e_avg = ggx::average_albedo_lookup(alpha);
        let coloured = base.with_colour(material.base_color, material.metallic);
        Prepared {
            alpha,
            e_row,
            s_row,
            e_avg,
            fms_metal: coloured
                .f0_metal
                .map(|c| ggx::multiscatter_fms(e_avg, c + (1.0 - c) / 21.0)),
            fms_dielectric: ggx::multiscatter_fms(e_avg, dielectric_fss(base.ior)),
            ..coloured
        }
    }
}

impl Prepared {
    /// This material with another base colour and metallic weight (a
    /// textured material at one point): everything that depends on them,
    /// as [`Material::prepare`] sets it, and the rest kept (it depends on
    /// the roughness and IOR alone).
    pub fn with_colour(&self, base_color: [f64; 3], metallic: f64) -> Prepared {
        let f0_metal = base_color.map(|c| c.clamp(0.0, 1.0));
        let e_avg = self.e_avg;
        Prepared {
            model: self.model,
            alpha: self.alpha,
            metallic: if self.dielectric > 0.0 {
                metallic.clamp(0.0, 1.0)
            } else {
                0.0
            },
            ior: self.ior,
            dielectric: self.dielectric,
            f0_metal,
            base: base_color.map(|c| c.max(0.0)),
            fms_metal: f0_metal.map(|c| ggx::multiscatter_fms(e_avg, c + (1.0 - c) / 21.0)),
            fms_dielectric: self.fms_dielectric,
            e_avg,
            // Not shared per shading point: a point's material is its own.
            roughness_nodes: None,
            e_row: self.e_row.clone(),
            s_row: self.s_row,
        }
    }

    /// This material (prepared from `material`) with its roughness nodes,
    /// for a roughness texture: see [`Prepared::at`].
    pub fn with_roughness_nodes(mut self, material: &Material) -> Prepared {
        self.roughness_nodes = RoughnessNodes::new(material, self.model).map(std::sync::Arc::new);
        self
    }

    /// This material as a texture makes it at one point (`here`: the same
    /// material with the texture's base colour, metallic weight and
    /// roughness; `factors` the material itself): the base colour and
    /// metallic weight set anew, and, where the roughness differs, the
    /// tables' rows from the roughness nodes (or, without them, prepared
    /// afresh).
    pub fn at(&self, factors: &Material, here: &Material) -> Prepared {
        if here.roughness == factors.roughness || self.model != Model::Principled {
            return self.with_colour(here.base_color, here.metallic);
        }
        match &self.roughness_nodes {
            Some(nodes) => nodes.prepare(self, here),
            None => here.prepare(self.model),
        }
    }
}

/// Linear interpolation in a row over [0, 1] with nodes k/(n − 1), as
/// Cycles' lookup tables read (exactly the trilinear lookup with the other
/// coordinates fixed).
#[inline]
fn row_lookup(row: &[f64], x: f64) -> f64 {
    let n = (row.len() - 1) as f64;
    let x = x.clamp(0.0, 1.0) * n;
    let i = x.floor().min(n - 1.0);
    let f = x - i;
    let i = i as usize;
    row[i] * (1.0 - f) + row[i + 1] * f
}

/// The albedo row E(μ) at one roughness, over μ in [0, 1] with nodes
/// k/(N − 1), read through the C² cubic spline that interpolates its
/// nodes rather than linearly as Cycles' lookup reads. The edge pass
/// integrates the BSDF over a fillet's normal angle, along which N·V sweeps
/// across the nodes: a linear read puts a kink in the integrand at every
/// node, which Gauss–Legendre quadrature must cut at to converge, and the
/// spline has none (its third derivative jumps, far below the quadrature's
/// tolerance). At the nodes both reads agree. Between them the spline is
/// the closer to the exact albedo: from N·V = 0.1 on, for roughness 0.19
/// and up, within 1.4e-4 of it where the linear read is up to 1.3e-3 off
/// (`albedo_spline_is_closer_to_the_exact_albedo`). Over that range it
/// departs from Cycles by Cycles' own interpolation error, which changes
/// the multiscatter factor 1 + F_ms (1 − E)/E by at most 0.15%. Below
/// roughness 0.19 the table does not resolve E's turn near grazing, and
/// the spline is the further off: from N·V = 0.1 on, 1.4e-4 against the
/// linear read's 0.5e-4 at ρ = 2/31, 7.2e-4 against 2.8e-4 at 3/31, and
/// 9.2e-4 against 8.1e-4 at 4/31. The Fresnel
/// factor s, which weighs the diffuse layer, is still read linearly as
/// Cycles does: the edge layer's specular integrand does not depend on it.
///
/// With node spacing 1 (x = μ (N − 1)) the spline on [i, i + 1] is
///   S = (1 − t) y_i + t y_{i+1} + ((1 − t)³ − (1 − t)) M_i/6 + (t³ − t) M_{i+1}/6
/// with t = x − i and M its second derivatives at the nodes, which solve
/// M_{i−1} + 4 M_i + M_{i+1} = 6 (y_{i−1} − 2 y_i + y_{i+1}), the ends
/// clamped to the slopes of the parabolas through the first and the last
/// three nodes (de Boor, A Practical Guide to Splines, ch. IV).
#[derive(Clone, Debug)]
struct SmoothRow<const N: usize> {
    values: [f64; N],
    curvature: [f64; N],
}

impl<const N: usize> SmoothRow<N> {
    fn new(values: [f64; N]) -> Self {
        let y = &values;
        let n = N - 1;
        // End slopes (in node units) from the parabolas through three nodes.
        let d0 = (-3.0 * y[0] + 4.0 * y[1] - y[2]) / 2.0;
        let dn = (3.0 * y[n] - 4.0 * y[n - 1] + y[n - 2]) / 2.0;
        // The tridiagonal system a_i M_{i−1} + b_i M_i + c_i M_{i+1} = r_i,
        // solved by forward elimination and back substitution.
        let mut diag = [4.0; N];
        let mut rhs = [0.0; N];
        (diag[0], diag[n]) = (2.0, 2.0);
        rhs[0] = 6.0 * ((y[1] - y[0]) - d0);
        rhs[n] = 6.0 * (dn - (y[n] - y[n - 1]));
        for i in 1..n {
            rhs[i] = 6.0 * (y[i - 1] - 2.0 * y[i] + y[i + 1]);
        }
        // Every off-diagonal entry is 1.
        for i in 1..N {
            let m = 1.0 / diag[i - 1];
            diag[i] -= m;
            rhs[i] -= m * rhs[i - 1];
        }
        let mut curvature = [0.0; N];
        curvature[n] = rhs[n] / diag[n];
        for i in (0..n).rev() {
            curvature[i] = (rhs[i] - curvature[i + 1]) / diag[i];
        }
        SmoothRow { values, curvature }
    }

    /// The row at μ (clamped to [0, 1]).
    #[inline]
    fn at(&self, mu: f64) -> f64 {
        let n = (N - 1) as f64;
        let x = mu.clamp(0.0, 1.0) * n;
        let i = x.floor().min(n - 1.0);
        let t = x - i;
        let i = i as usize;
        let u = 1.0 - t;
        let (m0, m1) = (self.curvature[i], self.curvature[i + 1]);
        u * self.values[i]
            + t * self.values[i + 1]
            + ((u * u - 1.0) * u * m0 + (t * t - 1.0) * t * m1) * (1.0 / 6.0)
    }
}

impl Prepared {
    /// Set up the BSDF for a view at cos θ = `mu` from the normal.
    #[inline]
    pub fn setup(&self, mu: f64) -> ViewSetup {
        let (alpha, metallic, f0_metal) = (self.alpha, self.metallic, self.f0_metal);
        let f0 = fresnel::f0_from_ior(self.ior);
        let (metal_ms, dielectric_ms, diffuse_weight) = match self.model {
            Model::Principled => {
                let e = self.e_row.at(mu);
                // (1 − E)/E, shared by every multiscatter factor.
                let lost = (1.0 - e.max(1e-6)) / e.max(1e-6);
                let metal_ms = if metallic > 0.0 {
                    self.fms_metal.map(|fms| 1.0 + fms * lost)
                } else {
                    [1.0; 3]
                };
                if metallic >= 1.0 {
                    (metal_ms, 1.0, 0.0)
                } else {
                    let dielectric_ms = 1.0 + self.fms_dielectric * lost;
                    // The layer albedo: E (1 + F_ms (1 − E)/E) mix(F0, 1, s),
                    // times the layer's weight.
                    let s = row_lookup(&self.s_row, mu);
                    let layer = e * dielectric_ms * (f0 + (1.0 - f0) * s) * self.dielectric;
                    (
                        metal_ms,
                        dielectric_ms * self.dielectric,
                        (1.0 - layer).clamp(0.0, 1.0),
                    )
                }
            }
            Model::Blinn { .. } => (
                [1.0; 3],
                self.dielectric,
                1.0 - fresnel::dielectric(mu, self.ior) * self.dielectric,
            ),
        };
        ViewSetup {
            model: self.model,
            alpha,
            metallic,
            f0_metal,
            metal_ms,
            dielectric_ms,
            ior: self.ior,
            diffuse: self
                .base
                .map(|c| (1.0 - metallic) * c * diffuse_weight * FRAC_1_PI),
        }
    }

    /// [`Prepared::setup`] at N·V = `nv[k]` and then
    /// [`ViewSetup::eval_cos_split`] at lane k's cosines, for four sets of
    /// cosines at once and the Principled model only (the diffuse and
    /// specular parts, per channel and lane): the same operations in the
    /// same order, so the same values to the bit, written as lane loops
    /// that a compiler can vectorise (the φ-integral's nodes come four at a
    /// time). `None` for the cos^k model.
    #[inline]
    pub fn eval_cos_split4(
        &self,
        nl: [f64; 4],
        nv: [f64; 4],
        nh: [f64; 4],
        hl: [f64; 4],
    ) -> Option<(ColourLanes, ColourLanes)> {
        if self.model != Model::Principled {
            return None;
        }
        let (alpha, metallic) = (self.alpha, self.metallic);
        let f0 = fresnel::f0_from_ior(self.ior);
        let (mut e, mut lost) = ([0.0; 4], [0.0; 4]);
        for k in 0..4 {
            e[k] = self.e_row.at(nv[k]);
            lost[k] = (1.0 - e[k].max(1e-6)) / e[k].max(1e-6);
        }
        let mut metal_ms = [[1.0; 4]; 3];
        if metallic > 0.0 {
            for c in 0..3 {
                for k in 0..4 {
                    metal_ms[c][k] = 1.0 + self.fms_metal[c] * lost[k];
                }
            }
        }
        let (mut dielectric_ms, mut diffuse_weight) = ([1.0; 4], [0.0; 4]);
        if metallic < 1.0 {
            for k in 0..4 {
                let ms = 1.0 + self.fms_dielectric * lost[k];
                let s = row_lookup(&self.s_row, nv[k]);
                let layer = e[k] * ms * (f0 + (1.0 - f0) * s) * self.dielectric;
                dielectric_ms[k] = ms * self.dielectric;
                diffuse_weight[k] = (1.0 - layer).clamp(0.0, 1.0);
            }
        }
        let mut lit = [false; 4];
        for k in 0..4 {
            lit[k] = nl[k] > 0.0 && nv[k] > 0.0;
        }
        let mut diffuse = [[0.0; 4]; 3];
        for c in 0..3 {
            let d = (1.0 - metallic) * self.base[c];
            for k in 0..4 {
                let v = d * diffuse_weight[k] * FRAC_1_PI * nl[k];
                diffuse[c][k] = if lit[k] { v } else { 0.0 };
            }
        }
        let mut lobe = [0.0; 4];
        if alpha * alpha > 1e-7 {
            for k in 0..4 {
                lobe[k] = ggx::lobe_cos(nl[k], nv[k], nh[k], alpha);
            }
        }
        // (A pure metal has no dielectric part, a dielectric no metal one:
        // their Fresnel factors, times 0, are skipped.)
        let mut diel = [0.0; 4];
        if metallic < 1.0 {
            for k in 0..4 {
                diel[k] =
                    (1.0 - metallic) * fresnel::dielectric(hl[k], self.ior) * dielectric_ms[k];
            }
        }
        let mut specular = [[0.0; 4]; 3];
        for c in 0..3 {
            for k in 0..4 {
                let metal = if metallic > 0.0 {
                    metallic * fresnel::schlick(self.f0_metal[c], hl[k]) * metal_ms[c][k]
                } else {
                    0.0
                };
                let v = lobe[k] * (metal + diel[k]);
                specular[c][k] = if lit[k] { v } else { 0.0 };
            }
        }
        Some((diffuse, specular))
    }

    /// The specular lobe's GGX α (as the material's).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The specular lobe's angular width in normals: GGX's α, at least
    /// `floor`; the cos^k lobe's (k + 2)^−½ (its standard deviation in
    /// angle about the peak, for large k).
    pub fn lobe_width(&self, floor: f64) -> f64 {
        match self.model {
            Model::Principled => self.alpha.max(floor),
            Model::Blinn { exponent } => (1.0 / (exponent + 2.0)).sqrt(),
        }
    }

    pub fn model(&self) -> Model {
        self.model
    }
}

impl ViewSetup {
    /// f(l, v)·(N·L) per channel, from the cosines N·L, N·V, N·H and H·L
    /// (N the shading normal, H the half vector of L and V). Zero when
    /// either direction is below the surface.
    pub fn eval_cos(&self, nl: f64, nv: f64, nh: f64, hl: f64) -> [f64; 3] {
        let (d, s) = self.eval_cos_split(nl, nv, nh, hl);
        [d[0] + s[0], d[1] + s[1], d[2] + s[2]]
    }

    /// [`Self::eval_cos`] as its (diffuse, specular) parts.
    #[inline]
    pub fn eval_cos_split(&self, nl: f64, nv: f64, nh: f64, hl: f64) -> ([f64; 3], [f64; 3]) {
        if nl <= 0.0 || nv <= 0.0 {
            return ([0.0; 3], [0.0; 3]);
        }
        let diffuse = self.diffuse.map(|d| d * nl);
        let lobe = match self.model {
            Model::Principled => {
                if self.alpha * self.alpha <= 1e-7 {
                    return (diffuse, [0.0; 3]);
                }
                ggx::lobe_cos(nl, nv, nh, self.alpha)
            }
            Model::Blinn { exponent } => {
                (exponent + 2.0) / (2.0 * PI) * nh.max(0.0).powf(exponent) / (4.0 * nv)
            }
        };
        // (A pure metal has no dielectric part, a dielectric no metal one:
        // their Fresnel factors, times 0, are skipped.)
        let diel = if self.metallic < 1.0 {
            (1.0 - self.metallic) * fresnel::dielectric(hl, self.ior) * self.dielectric_ms
        } else {
            0.0
        };
        let mut specular = [0.0; 3];
        for c in 0..3 {
            let metal = if self.metallic > 0.0 {
                self.metallic * fresnel::schlick(self.f0_metal[c], hl) * self.metal_ms[c]
            } else {
                0.0
            };
            specular[c] = lobe * (metal + diel);
        }
        (diffuse, specular)
    }

    /// The specular lobe's GGX α (0 for the cos^k lobe).
    pub fn alpha(&self) -> f64 {
        match self.model {
            Model::Principled => self.alpha,
            Model::Blinn { .. } => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A material prepared at a texture's roughness through the roughness
    /// nodes is the material prepared there, to round-off: every BSDF
    /// value of a sweep over roughness (nodes, between them, the ends),
    /// colour, metallic weight, IOR and angles within 1e-12 relative.
    #[test]
    fn roughness_nodes_prepare_as_prepare_does() {
        let factors = Material {
            base_color: [0.9, 0.5, 0.2],
            metallic: 0.3,
            roughness: 0.5,
            ior: 1.7,
            ..Material::default()
        };
        let base = factors
            .prepare(Model::Principled)
            .with_roughness_nodes(&factors);
        let mut worst = 0.0f64;
        for r in [
            0.0,
            0.02,
            1.0 / 31.0,
            0.1,
            0.2,
            1.0 / 3.0,
            0.45,
            0.61,
            0.8,
            0.97,
            1.0,
        ] {
            for (colour, metallic) in [
                ([0.9, 0.5, 0.2], 0.3),
                ([0.2, 0.7, 0.9], 1.0),
                ([0.5; 3], 0.0),
            ] {
                let here = Material {
                    base_color: colour,
                    metallic,
                    roughness: r,
                    ..factors
                };
                let (fast, exact) = (base.at(&factors, &here), here.prepare(Model::Principled));
                for mu in [0.05, 0.3, 0.7, 1.0] {
                    for (nl, nh, hl) in [(0.6, 0.9, 0.8), (0.2, 0.99, 0.4), (1.0, 0.8, 0.9)] {
                        let a = fast.setup(mu).eval_cos(nl, mu, nh, hl);
                        let b = exact.setup(mu).eval_cos(nl, mu, nh, hl);
                        for c in 0..3 {
                            worst = worst.max((a[c] - b[c]).abs() / b[c].abs().max(1e-300));
                        }
                    }
                }
            }
        }
        assert!(worst < 1e-12, "worst relative difference {worst:e}");
    }
    use crate::shade::ggx::spherical_direction as dir;
    use glam::DVec3;

    /// The prepared rows reproduce the table lookups at every node, the
    /// Fresnel row everywhere. The albedo spline, between the nodes,
    /// against the exact albedo (`ggx::albedo`) at table roughness nodes
    /// 6/31–31/31 (between roughness rows the table's bilinear read in ρ
    /// adds its own error to both), for N·V from 0.1 on: the spline is
    /// never further off than the linear read by more than 1e-6, and within
    /// 2e-4 of the exact albedo (measured 1.4e-4, the linear read 1.3e-3).
    /// A white metal's multiscatter factor through the two reads differs by
    /// at most 2e-3 (measured 1.5e-3). Below, at 1/31–5/31, where the table
    /// does not resolve E's turn near grazing, the spline is the further
    /// off at 1/31–4/31; each roughness is printed, and the spline held
    /// within 1e-3 (measured at most 9.2e-4, at 4/31, where the linear read
    /// is 8.1e-4 off; at 3/31 7.2e-4 against 2.8e-4).
    /// Four points at once ([`Prepared::eval_cos_split4`]) are the four
    /// one at a time (`setup` then `eval_cos_split`), to the bit, for
    /// metals, dielectrics (IOR 1.5 and 2.2) and blends (1.5 and 1.33), over roughness, lit and unlit
    /// cosines; the cos^k model has no four-at-once path.
    #[test]
    fn four_points_at_once_are_four_one_at_a_time() {
        let mut rng = crate::test_rng::XorShift::new(0x51D_F00D);
        let mut checked = 0;
        for (metallic, ior) in [(0.0, IOR), (0.0, 2.2), (0.4, IOR), (0.4, 1.33), (1.0, IOR)] {
            for r in [0.02, 0.1, 0.35, 0.8, 1.0] {
                let m = Material {
                    base_color: [0.8, 0.5, 0.2],
                    metallic,
                    roughness: r,
                    emission: [0.0; 3],
                    surface: Surface::Principled,
                    ior,
                };
                let p = m.prepare(Model::Principled);
                for _ in 0..200 {
                    let mut lane = || 1.2 * rng.unit() - 0.2;
                    let (nl, nv, nh, hl) = (
                        [0; 4].map(|_| lane()),
                        [0; 4].map(|_| lane()),
                        [0; 4].map(|_| lane()),
                        [0; 4].map(|_| lane()),
                    );
                    let (d4, s4) = p.eval_cos_split4(nl, nv, nh, hl).expect("Principled");
                    for k in 0..4 {
                        let (d, s) = p.setup(nv[k]).eval_cos_split(nl[k], nv[k], nh[k], hl[k]);
                        for c in 0..3 {
                            assert_eq!(d4[c][k].to_bits(), d[c].to_bits(), "diffuse {c} lane {k}");
                            assert_eq!(s4[c][k].to_bits(), s[c].to_bits(), "specular {c} lane {k}");
                        }
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 5 * 5 * 200 * 4);
        let blinn = Material {
            base_color: [0.8; 3],
            metallic: 0.0,
            roughness: 0.3,
            emission: [0.0; 3],
            surface: Surface::Principled,
            ior: IOR,
        }
        .prepare(Model::Blinn { exponent: 20.0 });
        assert!(blinn
            .eval_cos_split4([0.5; 4], [0.5; 4], [0.9; 4], [0.7; 4])
            .is_none());
    }

    #[test]
    fn albedo_spline_is_closer_to_the_exact_albedo() {
        let (mut spline_worst, mut linear_worst, mut factor_worst) = (0.0f64, 0.0f64, 0.0f64);
        let mut low_worst = 0.0f64;
        for r in 1..=31 {
            let rho = r as f64 / 31.0;
            let m = Material {
                base_color: [0.6, 0.05, 0.04],
                metallic: 0.3,
                roughness: rho,
                emission: [0.0; 3],
                surface: Surface::Principled,
                ior: IOR,
            };
            let p = m.prepare(Model::Principled);
            for k in 0..ggx::TABLE_SIZE {
                let mu = k as f64 / (ggx::TABLE_SIZE - 1) as f64;
                assert!((p.e_row.at(mu) - ggx::albedo_lookup(mu, m.alpha())).abs() < 1e-12);
            }
            for k in 0..=100 {
                let mu = k as f64 / 100.0;
                let s = fresnel_factor(mu, m.alpha(), IOR);
                assert!((row_lookup(&p.s_row, mu) - s).abs() < 1e-12);
            }
            let (mut spline, mut linear) = (0.0f64, 0.0f64);
            // A white metal's multiscatter factor (F_ss = 1, the largest
            // F_ms), through either read.
            let e_avg = ggx::average_albedo_lookup(m.alpha());
            let factor = |e: f64| ggx::multiscatter_from(e, e_avg, 1.0);
            for i in 0..=300 {
                let mu = 0.1 + 0.9 * (i as f64 + 0.5) / 301.0;
                let exact = ggx::albedo(mu, m.alpha());
                let (e_spline, e_linear) = (p.e_row.at(mu), ggx::albedo_lookup(mu, m.alpha()));
                spline = spline.max((e_spline - exact).abs());
                linear = linear.max((e_linear - exact).abs());
                if r >= 6 {
                    let change = (factor(e_spline) / factor(e_linear) - 1.0).abs();
                    factor_worst = factor_worst.max(change);
                }
            }
            if r < 6 {
                eprintln!("albedo at ρ = {r}/31: spline {spline:.2e}, linear {linear:.2e} off");
                low_worst = low_worst.max(spline);
                continue;
            }
            assert!(
                spline <= linear + 1e-6,
                "ρ {rho}: spline {spline:e}, linear {linear:e}"
            );
            spline_worst = spline_worst.max(spline);
            linear_worst = linear_worst.max(linear);
        }
        eprintln!(
            "albedo from N·V 0.1: spline {spline_worst:.2e}, linear {linear_worst:.2e} off; \
             multiscatter factors differ by {factor_worst:.2e}"
        );
        assert!(spline_worst < 2e-4, "spline {spline_worst:e}");
        assert!(factor_worst < 2e-3, "multiscatter factor {factor_worst:e}");
        assert!(low_worst < 1e-3, "spline below ρ 6/31: {low_worst:e}");
    }

    fn eval(m: &Material, l: DVec3, v: DVec3) -> [f64; 3] {
        let h = (l + v).normalize();
        m.setup(Model::Principled, v.z)
            .eval_cos(l.z, v.z, h.z, h.dot(l))
    }

    /// White furnace for the metal: a white metal reflects all light (its
    /// compensated albedo is 1 within the table's interpolation).
    #[test]
    fn white_metal_furnace() {
        let m = Material {
            base_color: [1.0; 3],
            metallic: 1.0,
            roughness: 0.5,
            emission: [0.0; 3],
            surface: Surface::Principled,
            ior: IOR,
        };
        for theta_o in [0.2f64, 0.8, 1.2] {
            let v = dir(theta_o, 0.0);
            let nodes = ggx::gauss_legendre(200);
            let mut sum = 0.0;
            for &(a, wa) in &nodes {
                for &(b, wb) in &nodes {
                    let (t, p) = (a * PI / 2.0, b * 2.0 * PI);
                    let l = dir(t, p);
                    sum += wa * wb * PI / 2.0 * 2.0 * PI * t.sin() * eval(&m, l, v)[0];
                }
            }
            assert!((sum - 1.0).abs() < 0.02, "θo {theta_o}: albedo {sum}");
        }
    }

    /// Reciprocity holds for the single-scattering core; the multiscatter
    /// factor and the diffuse layer weight depend on μo only (as in
    /// Cycles), so only a white metal is exactly reciprocal, at μi = μo.
    #[test]
    fn specular_lobe_is_reciprocal() {
        let m = Material {
            base_color: [0.9, 0.6, 0.3],
            metallic: 1.0,
            roughness: 0.4,
            emission: [0.0; 3],
            surface: Surface::Principled,
            ior: IOR,
        };
        let (l, v) = (dir(0.7, 0.3), dir(0.7, 2.5));
        let (a, b) = (eval(&m, l, v), eval(&m, v, l));
        for c in 0..3 {
            let (fa, fb) = (a[c] / l.z, b[c] / v.z);
            assert!((fa - fb).abs() < 1e-12 * fa.max(1.0), "{fa} vs {fb}");
        }
    }

    /// The Fresnel factor table: at a mirror it is the exact remapped
    /// Fresnel, and it lies in [0, 1] and grows towards grazing views.
    #[test]
    fn fresnel_factor_table_is_sane() {
        let f0 = fresnel::f0_from_ior(IOR);
        // ρ = 0 row at a node of z: compare with the exact curve at a μ node.
        let z_exact = ((IOR - 1.0) / (IOR + 1.0)).sqrt();
        assert!((z_exact.powi(4) - f0).abs() < 1e-12);
        for mu in [1.0, 0.6, 0.2] {
            let s = fresnel_factor(mu, 0.3 * 0.3, IOR);
            assert!((0.0..=1.0).contains(&s));
        }
        assert!(fresnel_factor(0.1, 0.09, IOR) > fresnel_factor(0.9, 0.09, IOR));
    }

    /// A dielectric's diffuse layer is dimmed by its specular albedo: at
    /// normal incidence about F0 = 4% (plus a little for roughness).
    #[test]
    fn diffuse_weight_is_one_minus_specular_albedo() {
        let m = Material {
            base_color: [1.0; 3],
            metallic: 0.0,
            roughness: 0.3,
            emission: [0.0; 3],
            surface: Surface::Principled,
            ior: IOR,
        };
        let s = m.setup(Model::Principled, 1.0);
        let w = s.diffuse[0] * PI;
        assert!(w > 0.94 && w < 0.962, "diffuse weight {w}");
    }
}
