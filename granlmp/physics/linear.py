"""The linearized dynamics of a precompressed scene about its static state: its modes, its density of states,
and, for a periodic chain, its dispersion relation and band gaps.

About the static state (granlmp/physics/statics.py) the motion obeys M u'' = -K u to first order in the
displacements, K the stiffness matrix at the static overlaps (:func:`~granlmp.physics.statics.stiffness_matrix`).
Its modes solve K v = omega^2 M v. Where every contact's normal lies along x (a straight 1D chain), x and y
decouple and y is never excited: the modes are then those of x alone (in y the compressed contacts' geometric
softening, which no wall holds, would give unstable directions that the straight chain never takes).

A periodic chain (its bead kinds repeating with period p, contacts all alike along a period) has the Bloch
modes of its unit cell: for wavenumber q (rad per cell), D(q) = sum over the cell's springs, with the coupling
to the next cell's first bead carrying exp(i q), and omega(q)^2 the eigenvalues of M^-1/2 D(q) M^-1/2. For a
monatomic chain omega = 2 sqrt(k/m) |sin(q/2)|, cut off at 2 sqrt(k/m); for a diatomic one the acoustic band
ends at sqrt(2k / m_heavy), the optical band spans sqrt(2k / m_light) to sqrt(2k (1/m_1 + 1/m_2)), and between
them lies the gap. Frequencies here are angular (rad/s) unless named _hz; damping is left out (undamped modes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError

#: Dense eigen-analysis up to this many degrees of freedom (about 10 s on one core at 6,000).
MAX_DENSE_DOF = 6000
#: A contact's normal counts as along x when its y component is below this (exactly 0 in a straight chain).
ALONG_X = 1e-12


@dataclass(frozen=True)
class Modes:
    """The modes of a precompressed scene: angular frequencies (rad/s, ascending; negative for unstable
    directions: -sqrt(-lambda)), mode shapes (columns, mass-normalized, over ``dof``), and which degrees of
    freedom they span (indices 2 n + 0 for bead n's x, 2 n + 1 for its y)."""

    omega: np.ndarray
    shapes: np.ndarray
    dof: np.ndarray
    longitudinal_only: bool

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega / (2.0 * math.pi)

    def density_of_states(self, bins: int = 60) -> tuple[np.ndarray, np.ndarray]:
        """(bin centres rad/s, modes per rad/s) of the stable modes' frequencies."""
        stable = self.omega[self.omega > 0]
        counts, edges = np.histogram(stable, bins=bins)
        return 0.5 * (edges[1:] + edges[:-1]), counts / np.diff(edges)


def linear_modes(prepared) -> Modes:
    """The modes of ``prepared`` (a precompressed PreparedScene) about its static state (module docstring)."""
    from scipy.linalg import eigh

    from .statics import stiffness_matrix

    k = stiffness_matrix(prepared)
    net = prepared.network
    normals_y = np.abs(prepared.offsets(net.pair_i, net.pair_j)[:, 1]) if net.n_pairs else np.zeros(0)
    walls_y = np.abs(net.wall_normal[:, 1]) if net.n_wall_contacts else np.zeros(0)
    along_x = bool((normals_y <= ALONG_X * net.pair_contact_m.max()).all() and (walls_y <= ALONG_X).all())
    dof = np.arange(0, 2 * prepared.n_beads, 2) if along_x else np.arange(2 * prepared.n_beads)
    if len(dof) > MAX_DENSE_DOF:
        raise SceneError(f"the eigen-analysis of {len(dof)} degrees of freedom is dense (O(n^3)); granlmp takes at "
                         f"most {MAX_DENSE_DOF}: a smaller scene, or the chain's unit cell (granlmp modes "
                         f"--dispersion)")
    kd = k[dof][:, dof].toarray()
    mass = np.repeat(prepared.mass, 2)[dof]
    lam, shapes = eigh(kd, np.diag(mass))
    omega = np.sign(lam) * np.sqrt(np.abs(lam))
    return Modes(omega=omega, shapes=shapes, dof=dof, longitudinal_only=along_x)


@dataclass(frozen=True)
class Dispersion:
    """The Bloch bands of a periodic chain: wavenumbers q (rad per cell, 0..pi), omega (n_q, p) rad/s ascending
    per q, the cell's kinds and length (m), and the gaps between consecutive bands (rad/s, (low, high))."""

    q: np.ndarray
    omega: np.ndarray
    kinds: tuple[str, ...]
    cell_m: float
    springs_n_m: np.ndarray | None = None   # the cell's linear contact stiffnesses: spring s joins bead s to s + 1
    masses_kg: np.ndarray | None = None     # the cell's beads' masses

    def decay_per_cell(self, omega) -> np.ndarray:
        """The amplitude's decay rate mu (per cell, nepers) of a wave at angular frequency ``omega`` (rad/s, any
        shape): 0 in a band, > 0 in a gap, where a driven chain's amplitude falls as exp(-mu n) over n cells.

        From the cell's transfer matrix T(omega): u_{n+1} = ((k_{n-1} + k_n - m_n omega^2) u_n - k_{n-1} u_{n-1})
        / k_n over its beads; det T = 1, so its eigenvalues are exp(+-i q) in a band and exp(+-mu) (times -1 in
        a gap at the cell's zone edge) where |tr T| / 2 = cosh mu > 1.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        k, m = self.springs_n_m, self.masses_kg
        out = np.empty(w.shape)
        for n, wn in np.ndenumerate(w):
            t = np.eye(2)
            for b in range(len(m)):
                k_before, k_after = k[b - 1], k[b]   # the cell repeats: bead 0's spring before is the last
                step = np.array([[(k_before + k_after - m[b] * wn * wn) / k_after, -k_before / k_after], [1.0, 0.0]])
                t = step @ t
            half_trace = abs(np.trace(t)) / 2.0
            out[n] = math.acosh(half_trace) if half_trace > 1.0 else 0.0
        return out if np.ndim(omega) else out[0]

    @property
    def gaps(self) -> list[tuple[float, float]]:
        top = self.omega.max(axis=0)
        bottom = self.omega.min(axis=0)
        return [(float(top[b]), float(bottom[b + 1])) for b in range(self.omega.shape[1] - 1)
                if bottom[b + 1] > top[b]]


def unit_cell(kinds: list[str]) -> int:
    """The shortest period p of a sequence of kinds (the whole length where it does not repeat)."""
    n = len(kinds)
    for p in range(1, n + 1):
        if all(kinds[i] == kinds[i % p] for i in range(n)):
            return p
    return n


def dispersion(prepared, chain: int | None = None, n_q: int = 201) -> Dispersion:
    """The Bloch bands of ``chain`` (default the struck one) of a precompressed scene, taken as the infinite
    repetition of its unit cell: the period of its kinds, with the contact stiffnesses of the period in the
    chain's middle at the static state (a periodic chain's are all alike there, up to the wall's end effects)."""
    chain = prepared.struck_chain if chain is None else chain
    columns = prepared.chain_columns(chain)
    kinds = [prepared.beads[c].kind for c in columns]
    p = unit_cell(kinds)
    if p * 3 > len(kinds):
        raise SceneError(f"chain {chain} does not repeat a unit cell at least 3 times (kinds {kinds[:12]}...): it has "
                         f"no dispersion relation; its modes are granlmp modes without --dispersion")
    stiffness = _chain_stiffness(prepared, columns)
    start = (len(columns) // 2 // p) * p
    if start + p >= len(columns):
        start -= p
    springs = stiffness[start:start + p]   # spring s joins bead start + s to bead start + s + 1
    mass = prepared.mass[columns[start:start + p]]
    q = np.linspace(0.0, math.pi, n_q)
    omega = np.empty((n_q, p))
    inv_root = 1.0 / np.sqrt(mass)
    for n, qn in enumerate(q):
        d = np.zeros((p, p), dtype=complex)
        for s, ks in enumerate(springs):
            a, b = s, (s + 1) % p
            phase = np.exp(1j * qn) if s == p - 1 else 1.0   # the last spring reaches the next cell's first bead
            d[a, a] += ks
            d[b, b] += ks
            d[a, b] -= ks * phase
            d[b, a] -= ks * np.conj(phase)
        dyn = inv_root[:, None] * d * inv_root[None, :]
        omega[n] = np.sqrt(np.maximum(np.linalg.eigvalsh(dyn), 0.0))
    cell = float(np.sum(2.0 * prepared.radius[columns[start:start + p]]))
    return Dispersion(q=q, omega=omega, kinds=tuple(kinds[start:start + p]), cell_m=cell, springs_n_m=springs.copy(),
                      masses_kg=mass.copy())


def _chain_stiffness(prepared, columns) -> np.ndarray:
    """The linear stiffness (3/2) k delta0^(1/2) (N/m) of each contact along a chain at its static state."""
    net = prepared.network
    if prepared.static is None:
        raise SceneError(f"scene {prepared.scene.name!r} has no precompression: its contacts' linear stiffness is "
                         f"zero (Hertz at zero overlap), so it has no dispersion relation; add [precompression]")
    d0 = prepared.offsets(net.pair_i, net.pair_j)
    delta = net.pair_contact_m - np.sqrt((d0 ** 2).sum(axis=1))
    k_lin = prepared.law.stiffness(net.pair_k, delta)
    out = []
    for a, b in zip(columns[:-1].tolist(), columns[1:].tolist()):
        n = net.pair_between(a, b)
        if n is None:
            raise SceneError(f"{prepared.label(a)} and {prepared.label(b)} do not touch: the chain is not one "
                             f"chain of contacts")
        out.append(k_lin[n])
    return np.array(out)
