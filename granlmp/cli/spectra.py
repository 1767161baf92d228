"""granlmp modes and spectrum: a precompressed scene's linear modes and band gaps, and a series' spectrum."""

from __future__ import annotations

import math

from .common import debug_option, load_scene, scene_argument, vocabulary


def _khz(omega: float) -> str:
    return f"{omega / (2e3 * math.pi):.5g} kHz"


def modes(args) -> int:
    import json

    from ..physics.linear import dispersion, linear_modes

    p, _ = load_scene(args.scene)
    result = linear_modes(p)
    bands = None
    if args.dispersion:
        bands = dispersion(p, args.chain)
    stable = result.omega[result.omega > 0]
    if args.json:
        data = {"scene": p.scene.name, "omega_rad_s": result.omega.tolist(), "longitudinal_only": result.longitudinal_only}
        if bands is not None:
            data.update({"cell": list(bands.kinds), "cell_m": bands.cell_m, "gaps_rad_s": bands.gaps,
                         "band_top_rad_s": bands.omega.max(axis=0).tolist(),
                         "band_bottom_rad_s": bands.omega.min(axis=0).tolist()})
        print(json.dumps(data, indent=2))
    else:
        root = math.sqrt(p.scene.zeta)
        print(f"{p.scene.name}: {len(result.omega)} modes about the static state under {p.scene.precompression.force_n:g} N"
              f" ({'x only: every contact along x' if result.longitudinal_only else 'x and y'})")
        if stable.size:
            print(f"  frequencies {_khz(stable.min())} to {_khz(stable.max())} ({stable.min() / root:.4g} to "
                  f"{stable.max() / root:.4g} rad per tau)")
        else:
            print("  no stable mode")
        if (result.omega < 0).any():
            print(f"  {int((result.omega < 0).sum())} unstable direction(s): compressed contacts no wall holds across")
        if bands is not None:
            print(f"  unit cell {'-'.join(bands.kinds)} ({bands.cell_m * 1e3:.4g} mm): bands " + ", ".join(
                f"{_khz(lo)}-{_khz(hi)}" for lo, hi in zip(bands.omega.min(axis=0), bands.omega.max(axis=0))))
            for low, high in bands.gaps:
                print(f"  band gap {_khz(low)} to {_khz(high)}")
            if not bands.gaps:
                print("  no band gap")
    if args.plot:
        from ..plots.spectra import modes_figure

        modes_figure(result, args.plot, dispersion=bands, title=f"{p.scene.name}: linear modes about the static state")
        if not args.json:
            print(f"  figure: {args.plot}")
    return 0


def spectrum(args) -> int:
    import json

    from ..analysis.spectra import spectrum as spectrum_of
    from ..analysis.spectra import transmission
    from ..io.series import Series

    series = Series.from_h5(args.series)
    result = spectrum_of(series, args.of) if args.over is None else transmission(series, args.of, args.over)
    f_peak, m_peak = result.peak()
    if args.json:
        print(json.dumps({"what": result.what, "unit": result.unit, "frequency_hz": result.frequency_hz.tolist(),
                          "magnitude": result.magnitude.tolist()}))
    else:
        print(f"{series.scene.name} ({series.engine}): {'transmission' if args.over else 'spectrum'} of "
              f"{result.what}, {len(result.frequency_hz)} "
              f"frequencies from 0 to {result.frequency_hz[-1] / 1e3:.5g} kHz (the frames' Nyquist frequency)")
        print(f"  largest component {f_peak / 1e3:.5g} kHz, |X| = {m_peak:.4g} {result.unit}")
    if args.plot:
        from ..plots.spectra import spectrum_figure

        spectrum_figure(result, args.plot, title=f"{series.scene.name} ({series.engine}): spectrum of {result.what}")
        if not args.json:
            print(f"  figure: {args.plot}")
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("modes", help="the linear modes of a precompressed scene about its static state; with "
                                     "--dispersion a periodic chain's Bloch bands and band gaps")
    scene_argument(p)
    p.add_argument("--dispersion", action="store_true", help="the Bloch bands of the chain's unit cell")
    p.add_argument("--chain", type=int, metavar="C", help="the chain of --dispersion (default: the struck one)")
    p.add_argument("--json", action="store_true", help="print the frequencies (rad/s) as JSON")
    p.add_argument("--plot", metavar="FILE", help="write the density of states (and the bands)")
    debug_option(p)
    p.set_defaults(func=modes, **vocabulary(p))

    p = sub.add_parser("spectrum", help="the spectrum of a series' signal: the transmitted force, a sensor, a bead's "
                                        "velocity, a contact's force, a drive; with --over a transmission spectrum")
    p.add_argument("series", metavar="SERIES.h5", help="a series.h5 or its run directory")
    p.add_argument("--of", default="transmitted", metavar="SIGNAL",
                   help="transmitted (default), sensor:NAME, bead:CHAIN:INDEX, contact:CHAIN:INDEX or drive:NAME")
    p.add_argument("--over", metavar="SIGNAL",
                   help="a transmission spectrum: --of's spectrum over this signal's (e.g. drive:NAME), frequency "
                        "by frequency")
    p.add_argument("--json", action="store_true", help="print the frequencies (Hz) and magnitudes as JSON")
    p.add_argument("--plot", metavar="FILE", help="write the spectrum's figure")
    debug_option(p)
    p.set_defaults(func=spectrum, **vocabulary(p))
