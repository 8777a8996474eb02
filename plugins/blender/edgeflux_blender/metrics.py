"""Image metrics shared by the harness (numpy). `edgeflux compare` computes
the same ones in Rust; a test checks that the two agree.

All images are float arrays of shape (H, W, 3), scene-linear.
- flux: the sum over pixels and channels (box-filtered radiance × area);
- relative RMSE: sqrt(mean((a − b)²)) / mean(|b|) over the pixels where the
  mask is true (all when no mask);
- the same after a 3×3 box blur of both images, for sub-pixel lines whose
  energy noise moves between neighbouring pixels;
- mean absolute error, relative to mean(|b|).
"""
import numpy as np


def blur3(img):
    """3×3 box blur with edge replication."""
    p = np.pad(img, ((1, 1), (1, 1), (0, 0)), mode="edge")
    h, w = img.shape[:2]
    return sum(p[dy:dy + h, dx:dx + w] for dy in range(3) for dx in range(3)) / 9.0


def covered(reference, fraction=1e-3):
    """Pixels carrying more than `fraction` of the reference's peak value."""
    lum = reference.sum(axis=2)
    peak = float(lum.max())
    return lum > fraction * peak if peak > 0 else np.zeros(lum.shape, bool)


def compare(ours, reference, mask=None):
    if ours.shape != reference.shape:
        raise ValueError(f"shapes differ: {ours.shape} vs {reference.shape}")
    m = np.ones(ours.shape[:2], bool) if mask is None else mask
    fo, fr = float(ours[m].sum()), float(reference[m].sum())
    scale = float(np.abs(reference[m]).mean()) if m.any() else 0.0
    def rel_rmse(a, b):
        return float(np.sqrt(np.mean((a[m] - b[m]) ** 2)) / scale) if scale > 0 else 0.0
    return {
        "flux_ours": fo,
        "flux_reference": fr,
        "flux_ratio": fo / fr if fr != 0 else float("inf"),
        "rel_rmse": rel_rmse(ours, reference),
        "rel_rmse_blur3": rel_rmse(blur3(ours), blur3(reference)),
        "rel_mae": float(np.mean(np.abs(ours[m] - reference[m])) / scale) if scale > 0 else 0.0,
        "pixels": int(m.sum()),
    }


def read_exr_rgb(path, layer=None):
    """R, G, B of an EXR's default layer (or of `layer`) as (H, W, 3) float32."""
    import OpenEXR

    f = OpenEXR.File(path, separate_channels=True)
    ch = f.channels()
    prefix = f"{layer}." if layer else ""
    return np.stack([np.asarray(ch[prefix + c].pixels, dtype=np.float32) for c in "RGB"], axis=-1)
