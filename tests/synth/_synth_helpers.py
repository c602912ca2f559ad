"""Shared helpers of the synth tests: a small pinhole camera and sub-pixel image registration."""

import numpy as np

from panodic.camera import Camera, intrinsic_matrix
from panodic.optics.views import CentralView
from panodic.synth.fastcam import fast


def pinhole_view(f_px=1000.0, size=(256, 256), center=(0, 0, -200), target=(0, 0, 0),
                 dist=None, up=(0, -1, 0)):
    w, h = size
    K = intrinsic_matrix(f_px, f_px, 0.5 * (w - 1), 0.5 * (h - 1))
    cam = Camera.look_at(K, center, target, up=up, dist=dist, image_size=size)
    return CentralView(fast(cam)), cam


def _upsampled_dft(data, upsample, n_out, offsets):
    rows, cols = data.shape
    kc = np.fft.ifftshift(np.arange(cols)) - cols // 2
    kr = np.fft.ifftshift(np.arange(rows)) - rows // 2
    oc = np.arange(n_out) - offsets[1]
    orr = np.arange(n_out) - offsets[0]
    col_k = np.exp(2j * np.pi / (cols * upsample) * oc[:, None] * kc[None, :])
    row_k = np.exp(2j * np.pi / (rows * upsample) * orr[:, None] * kr[None, :])
    return row_k @ data @ col_k.T


def register_translation(reference, current, upsample=1000):
    """(dx, dy) px with current(x) ~ reference(x - d): Hann-windowed cross-correlation, refined
    by the matrix-multiply upsampled DFT (Guizar-Sicairos et al. 2008), resolution 1/upsample."""
    win = np.outer(np.hanning(reference.shape[0]), np.hanning(reference.shape[1]))
    f = np.fft.fft2((reference - reference.mean()) * win)
    g = np.fft.fft2((current - current.mean()) * win)
    x = f * np.conj(g)
    cc = np.fft.ifft2(x)
    peak = np.array(np.unravel_index(np.argmax(np.abs(cc)), cc.shape), float)
    shape = np.array(cc.shape)
    wrap = peak > shape // 2
    peak[wrap] -= shape[wrap]
    n_out = int(np.ceil(upsample * 1.5))
    for up in (10, upsample):
        peak = np.round(peak * up) / up
        centre = np.fix(n_out / 2.0)
        cc = _upsampled_dft(x.conj(), up, n_out, centre - peak * up).conj()
        m = np.array(np.unravel_index(np.argmax(np.abs(cc)), cc.shape), float)
        peak = peak + (m - centre) / up
    return peak[::-1]
