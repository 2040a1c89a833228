"""The chain recursion of eq. (1), element-wise: the one source of the numpy backend and the compiled kernels.

The continued fraction and its derivation are those of :mod:`doe.response._chain` (module
docstring). These functions use element-wise arithmetic only: given numpy arrays they run
vectorised (:mod:`doe.response._chain`), and :mod:`doe.response._numba_kernels` compiles the very
same source for scalars. This module imports nothing of the package (a leaf), so that the
compiled kernels depend on nothing above them; nothing here validates its input
(see :func:`doe.response.frf.check_chain`).
"""

from __future__ import annotations


def chain_response(mass, stiffness, damping, omega):
    """STHT and AM of one chain (or a broadcast batch) at angular frequency ``omega``.

    ``mass[i]``, ``stiffness[i]``, ``damping[i]`` are element ``i`` of the chain
    (scalars, or arrays that broadcast with ``omega``); ``omega`` in rad/s.
    Returns the real and imaginary parts ``(stht_re, stht_im, am_re, am_im)``;
    DPMI is ``j omega AM``. Real arithmetic with one reciprocal per mass, so
    that numpy makes no complex temporaries and compiled code needs no complex
    division (``|d|^2`` stays far inside the float range for any physical
    chain: ``|d|`` is of the order of the springs).
    """
    n_masses = len(mass)
    omega_sq = omega * omega
    mu_re = mass[0] + 0.0 * omega
    mu_im = 0.0 * omega
    stht_re = 1.0 + 0.0 * omega
    stht_im = 0.0 * omega
    am_re, am_im = mu_re, mu_im
    for i in range(n_masses):
        z_re = stiffness[i]
        z_im = omega * damping[i]
        d_re = z_re - omega_sq * mu_re
        d_im = z_im - omega_sq * mu_im
        inv = 1.0 / (d_re * d_re + d_im * d_im)
        r_re = (z_re * d_re + z_im * d_im) * inv
        r_im = (z_im * d_re - z_re * d_im) * inv
        stht_re, stht_im = stht_re * r_re - stht_im * r_im, stht_re * r_im + stht_im * r_re
        am_re = r_re * mu_re - r_im * mu_im
        am_im = r_re * mu_im + r_im * mu_re
        if i + 1 < n_masses:
            mu_re = mass[i + 1] + am_re
            mu_im = am_im
    return stht_re, stht_im, am_re, am_im


def seat_stage(mu_re, mu_im, y_re, y_im, omega_sq):
    """One seat stage: ``T = 1 / (1 - w^2 mu y)`` as (re, im), ``y = 1 / (k + j w c)`` its compliance.

    This is ``r = z / (z - w^2 mu)`` of the recursion above, written with the
    compliance so that a rigid stage is ``y = 0``, ``T = 1``.
    """
    p_re = mu_re * y_re - mu_im * y_im
    p_im = mu_re * y_im + mu_im * y_re
    d_re = 1.0 - omega_sq * p_re
    d_im = -omega_sq * p_im
    inv = 1.0 / (d_re * d_re + d_im * d_im)
    return d_re * inv, -d_im * inv


def seat_stages(am_re, am_im, omega, seat_mass, cushion_y_re, cushion_y_im, frame_mass, frame_y_re, frame_y_im):
    """The chain continued two stages down: a seat (cushion, then suspension) under a body of apparent mass AM.

    With ``mu_s = seat_mass + AM``, the cushion ``T_c`` (seat surface over
    frame, :func:`seat_stage`), then ``mu_p = frame_mass + T_c mu_s`` and the
    suspension ``T_p`` (frame over floor). Returns the real and imaginary parts
    of ``T_c T_p`` (seat surface over floor), ``T_p`` and ``mu_p``
    (:mod:`doe.response.seat`). Element-wise, real arithmetic, like
    :func:`chain_response`.
    """
    omega_sq = omega * omega
    mu_re = seat_mass + am_re
    mu_im = am_im
    tc_re, tc_im = seat_stage(mu_re, mu_im, cushion_y_re, cushion_y_im, omega_sq)
    frame_mu_re = frame_mass + tc_re * mu_re - tc_im * mu_im
    frame_mu_im = tc_re * mu_im + tc_im * mu_re
    tp_re, tp_im = seat_stage(frame_mu_re, frame_mu_im, frame_y_re, frame_y_im, omega_sq)
    surface_re = tc_re * tp_re - tc_im * tp_im
    surface_im = tc_re * tp_im + tc_im * tp_re
    return surface_re, surface_im, tp_re, tp_im, frame_mu_re, frame_mu_im


def chain_jets(mass, stiffness, damping, omega, stht=True):
    """STHT and AM with their first two derivatives in ``omega`` (rad/s), same recursion.

    Returns ``(stht, stht', stht'', am, am', am'')``. The derivatives of
    ``r = z / d`` follow from differentiating ``z = r d`` (``z'' = 0``), which
    costs no extra division. ``stht=False`` skips the STHT product (returned as
    1, 0, 0), a fifth of the work, for callers that need the AM only; the AM
    is the same either way.
    """
    n_masses = len(mass)
    omega_sq = omega * omega
    mu = mass[0] + 0j
    mu1 = 0j * omega
    mu2 = 0j * omega
    p = 1.0 + 0j
    p1 = 0j * omega
    p2 = 0j * omega
    am, am1, am2 = mu, mu1, mu2
    for i in range(n_masses):
        z = stiffness[i] + 1j * omega * damping[i]
        z1 = 1j * damping[i]
        d = z - omega_sq * mu
        d1 = z1 - 2.0 * omega * mu - omega_sq * mu1
        d2 = -2.0 * mu - 4.0 * omega * mu1 - omega_sq * mu2
        # 1/d through |d|^2: a real division, no complex one (same rounding class,
        # and compiled code avoids the branches of a scaled complex division)
        inv = d.conjugate() * (1.0 / (d.real * d.real + d.imag * d.imag))
        r = z * inv
        r1 = (z1 - r * d1) * inv
        r2 = -(2.0 * r1 * d1 + r * d2) * inv
        if stht:
            p2 = p2 * r + 2.0 * p1 * r1 + p * r2
            p1 = p1 * r + p * r1
            p = p * r
        am = r * mu
        am1 = r1 * mu + r * mu1
        am2 = r2 * mu + 2.0 * r1 * mu1 + r * mu2
        if i + 1 < n_masses:
            mu = mass[i + 1] + am
            mu1 = am1
            mu2 = am2
    return p, p1, p2, am, am1, am2


def squared_magnitude_jets(jets, omega, which):
    """``|H|^2`` and its first two ``omega`` derivatives from :func:`chain_jets` output.

    ``which``: 0 = STHT, 1 = AM, 2 = DPMI (= j w AM).
    """
    p, p1, p2, am, am1, am2 = jets
    if which == 0:
        h, h1, h2 = p, p1, p2
    elif which == 1:
        h, h1, h2 = am, am1, am2
    else:
        h = 1j * omega * am
        h1 = 1j * (am + omega * am1)
        h2 = 1j * (2.0 * am1 + omega * am2)
    hc = h.conjugate()
    value = (hc * h).real
    slope = 2.0 * (hc * h1).real
    curvature = 2.0 * ((h1.conjugate() * h1).real + (hc * h2).real)
    return value, slope, curvature
