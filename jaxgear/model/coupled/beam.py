"""Timoshenko shaft elements: bending in two planes with shear and rotary inertia,
torsion, axial stretch, and the gyroscopic matrix (docs/coupled.md, section 2).

Each element joins two nodes with six degrees of freedom each, in this order
(:data:`NODE_DOFS`):

    x, y   translations normal to the shaft axis z (m)
    z      axial translation (m)
    tx, ty tilts: small rotations about x and about y (rad)
    phi    rotation about the axis (rad), positive counter-clockwise seen from +z

A rotation ``ty`` about y moves a point at axial position z by ``+ty z`` in x, so the
bending slope in the x-z plane is ``dx/dz = ty``; a rotation ``tx`` about x moves it by
``-tx z`` in y: ``dy/dz = -tx``. Shear strains are ``dx/dz - ty`` and ``dy/dz + tx``.

The fields along the element (local coordinate ``xi = s / L`` in [0, 1]) are those of
the exact static Timoshenko solution (Przemieniecki 1968; Friswell et al., *Dynamics of
Rotating Machines*, 2010, section 5.4), with the shear parameter

    Phi = 12 E I / (kappa G A L^2),

and linear fields for ``z`` and ``phi``. The matrices are the integrals of kinetic and
strain energy over the element (five-point Gauss quadrature, exact for these
polynomials):

    M = int rho A (x^2 + y^2 + z^2) + rho I (tx^2 + ty^2) + rho Ip phi^2
    K = int E I (tx'^2 + ty'^2) + kappa G A ((x' - ty)^2 + (y' + tx)^2) + E A z'^2 + G Ip phi'^2
    G = int rho Ip (tx ty' - ty tx')      (gyroscopic, per rad/s of spin; skew)

The spinning section's moment of momentum (``Ip Omega`` along the tilted axis) gives
``Id tx'' + Omega Ip ty' = M_x`` and ``Id ty'' - Omega Ip tx' = M_y`` for a disc, and the
element's ``Omega G`` is the same term spread along the shaft. ``I = pi (D^4 - d^4)/64``
is the diametral area moment, ``Ip = 2 I`` the polar one (m^4), ``A`` the area (m^2).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

#: The degrees of freedom of a node, in order.
NODE_DOFS = ("x", "y", "z", "tx", "ty", "phi")

# five-point Gauss-Legendre rule on [0, 1]
_G_X, _G_W = np.polynomial.legendre.leggauss(5)
_XI = (_G_X + 1.0) / 2.0
_W = _G_W / 2.0


def shear_coefficient(poisson, inner_ratio=0.0):
    """Shear coefficient kappa of a circular (tubular) section, Cowper (1966), as Friswell
    et al. (2010, Eq. 5.99) and ROSS use it:

        kappa = 6 (1 + nu) (1 + r^2)^2 / ((7 + 6 nu) (1 + r^2)^2 + (20 + 12 nu) r^2),

    ``6 (1 + nu) / (7 + 6 nu)`` for a solid shaft (0.8863 for steel, nu = 0.2993).

    Args:
        poisson: Poisson's ratio nu = E / (2 G) - 1.
        inner_ratio: inner over outer diameter r (0 for a solid shaft).
    """
    nu = poisson
    r2 = inner_ratio * inner_ratio
    q = (1.0 + r2) ** 2
    return 6.0 * (1.0 + nu) * q / ((7.0 + 6.0 * nu) * q + (20.0 + 12.0 * nu) * r2)


def section(outer_d, inner_d=0.0):
    """(A, I, Ip) of a circular tube (m^2, m^4, m^4): area, diametral and polar moments."""
    area = jnp.pi * (outer_d ** 2 - inner_d ** 2) / 4.0
    i_d = jnp.pi * (outer_d ** 4 - inner_d ** 4) / 64.0
    return area, i_d, 2.0 * i_d


def _bending_fields(xi, length, phi):
    """Timoshenko displacement and slope shape functions of one plane, for the plane's
    nodal values (w1, s1, w2, s2) with ``s = dw/dz`` at a node (pure bending).

    ``xi`` (g,) quadrature points; ``length``, ``phi`` (e,) per element. Returns
    (N_w, N_s, dN_w/dz, dN_s/dz), each shape (e, g, 4)."""
    x = xi[None, :]
    L = length[:, None]
    p = phi[:, None]
    d = 1.0 + p
    nw = jnp.stack([1 - 3 * x ** 2 + 2 * x ** 3 + (1 - x) * p,
                    L * (x - 2 * x ** 2 + x ** 3 + (x - x ** 2) * p / 2),
                    3 * x ** 2 - 2 * x ** 3 + x * p,
                    L * (-x ** 2 + x ** 3 + (x ** 2 - x) * p / 2)], axis=-1) / d[..., None]
    ns = jnp.stack([6 * (x ** 2 - x) / L,
                    1 - 4 * x + 3 * x ** 2 + (1 - x) * p,
                    -6 * (x ** 2 - x) / L,
                    -2 * x + 3 * x ** 2 + x * p], axis=-1) / d[..., None]
    dnw = jnp.stack([(-6 * x + 6 * x ** 2 - p) / L,
                     1 - 4 * x + 3 * x ** 2 + (1 - 2 * x) * p / 2,
                     (6 * x - 6 * x ** 2 + p) / L,
                     -2 * x + 3 * x ** 2 + (2 * x - 1) * p / 2], axis=-1) / d[..., None]
    dns = jnp.stack([6 * (2 * x - 1) / L ** 2,
                     (-4 + 6 * x - p) / L,
                     -6 * (2 * x - 1) / L ** 2,
                     (-2 + 6 * x + p) / L], axis=-1) / d[..., None]
    return nw, ns, dnw, dns


# where each plane's four values sit among the element's 12 DOFs, and their signs:
# plane x-z (x1, ty1, x2, ty2), slope +ty; plane y-z (y1, -tx1, y2, -tx2), slope dy/dz = -tx
_PLANE_A = np.zeros((4, 12))
_PLANE_A[[0, 1, 2, 3], [0, 4, 6, 10]] = 1.0
_PLANE_B = np.zeros((4, 12))
_PLANE_B[[0, 1, 2, 3], [1, 3, 7, 9]] = [1.0, -1.0, 1.0, -1.0]
_LIN_Z = np.zeros((2, 12))
_LIN_Z[[0, 1], [2, 8]] = 1.0
_LIN_PHI = np.zeros((2, 12))
_LIN_PHI[[0, 1], [5, 11]] = 1.0


def _fields(xi, length, phi):
    """Rows mapping the element's 12 DOFs (node 1 then node 2, :data:`NODE_DOFS`) to the
    six fields and their derivatives at the points ``xi``: dict of name -> (e, g, 12)."""
    nw, ns, dnw, dns = _bending_fields(xi, length, phi)
    a, b = jnp.asarray(_PLANE_A), jnp.asarray(_PLANE_B)
    lin = jnp.stack([1.0 - xi, xi], axis=-1)[None]                     # (1, g, 2)
    dlin = (jnp.array([-1.0, 1.0])[None, None, :] / length[:, None, None]) * jnp.ones_like(xi)[None, :, None]
    z, ph = jnp.asarray(_LIN_Z), jnp.asarray(_LIN_PHI)
    return {
        "x": nw @ a, "ty": ns @ a, "dx": dnw @ a, "dty": dns @ a,
        "y": nw @ b, "tx": -(ns @ b), "dy": dnw @ b, "dtx": -(dns @ b),
        "z": jnp.broadcast_to(lin @ z, nw.shape[:2] + (12,)), "dz": dlin @ z,
        "phi": jnp.broadcast_to(lin @ ph, nw.shape[:2] + (12,)), "dphi": dlin @ ph,
    }


def element_matrices(length, outer_d, inner_d, density, young, shear_modulus, kappa=None):
    """Mass, stiffness and gyroscopic matrices of Timoshenko elements.

    Args:
        length: element length L (m).
        outer_d, inner_d: outer and inner diameter (m); ``inner_d = 0`` for a solid shaft.
        density: rho (kg/m^3). young: E (Pa). shear_modulus: G (Pa).
        kappa: shear coefficient; default :func:`shear_coefficient` of the section.

    Each argument a number or an array over elements (broadcast together).

    Returns:
        (M (kg, kg m, kg m^2), K (N/m, N, N m/rad), G (kg m^2 per unit spin, so that the
        gyroscopic force is ``Omega G u'`` with Omega in rad/s)), each (12, 12) for scalar
        arguments, else (e, 12, 12).
    """
    args = jnp.broadcast_arrays(*(jnp.asarray(v, dtype=float) for v in
                                  (length, outer_d, inner_d, density, young, shear_modulus)))
    scalar = args[0].ndim == 0
    length, outer_d, inner_d, density, young, shear_modulus = (jnp.atleast_1d(v) for v in args)
    area, i_d, i_p = section(outer_d, inner_d)
    if kappa is None:
        kappa = shear_coefficient(young / (2.0 * shear_modulus) - 1.0, inner_d / outer_d)
    phi = 12.0 * young * i_d / (kappa * shear_modulus * area * length ** 2)
    f = _fields(jnp.asarray(_XI), length, phi)
    w = jnp.asarray(_W)[None, :] * length[:, None]                      # (e, g)

    def integral(coef, a, b):                                             # sum_g w coef a^T b
        return jnp.einsum("eg,egi,egj->eij", w, a, b) * coef[:, None, None]

    gx = f["dx"] - f["ty"]
    gy = f["dy"] + f["tx"]
    m = (integral(density * area, f["x"], f["x"]) + integral(density * area, f["y"], f["y"])
         + integral(density * area, f["z"], f["z"])
         + integral(density * i_d, f["tx"], f["tx"]) + integral(density * i_d, f["ty"], f["ty"])
         + integral(density * i_p, f["phi"], f["phi"]))
    k = (integral(young * i_d, f["dtx"], f["dtx"]) + integral(young * i_d, f["dty"], f["dty"])
         + integral(kappa * shear_modulus * area, gx, gx) + integral(kappa * shear_modulus * area, gy, gy)
         + integral(young * area, f["dz"], f["dz"]) + integral(shear_modulus * i_p, f["dphi"], f["dphi"]))
    g = integral(density * i_p, f["tx"], f["ty"]) - integral(density * i_p, f["ty"], f["tx"])
    if scalar:
        return m[0], k[0], g[0]
    return m, k, g
