"""``pamident analyze FILE``: PSDs, transmissibility and ISO 2631-1 metrics (docs/model/analysis.md, docs/cli.md#pamident-analyze).

Reads a §5.1 time series (recorded or simulated) with ``platform_acc_mps2`` and
``body_acc_mps2``, prints a summary (resolution and degrees of freedom, excited band, Tp peak,
a_w, VDV, MTVV, crest factor, SEAT), and optionally writes the JSON result and a figure
(PSDs with confidence bands, Tp and |H1|, H1 phase, coherence; excited band shaded).
"""

from __future__ import annotations

from ._common import (
    add_json_option,
    add_plot_option,
    add_recording_options,
    check_outputs,
    check_plot_suffix,
    emit,
    existing_file,
    positive_float,
    recording_options,
)

__all__ = ["register", "run"]


def register(subparsers) -> None:
    """Add the ``analyze`` sub-command."""
    p = subparsers.add_parser(
        "analyze",
        help="PSDs, transmissibility Tp/H1 and ISO 2631-1 comfort metrics of a time series",
        description="Welch PSDs of platform and body acceleration with overlap-corrected "
                    "chi-square confidence bands, the transmissibility Tp = "
                    "sqrt(G_body/G_platform) with H1, H2 and coherence, and the ISO 2631-1 "
                    "weighted rms, VDV, MTVV, crest factor and SEAT.",
    )
    p.add_argument("file", metavar="FILE", type=existing_file,
                   help="time-series CSV with time_s, platform_acc_mps2, body_acc_mps2")
    p.add_argument("--resolution", metavar="HZ", type=positive_float, default=None,
                   help="frequency resolution in Hz (default 0.05 for records of 180 s or "
                        "more, coarser for shorter ones: max(0.05, 9/duration))")
    p.add_argument("--weighting", choices=("Wd", "Wk"), default="Wd",
                   help="ISO 2631-1 frequency weighting: Wd horizontal (default), Wk vertical")
    p.add_argument("--band", metavar=("LO", "HI"), nargs=2, type=float, default=None,
                   help="excited band in Hz (default: where the platform PSD is at least "
                        "1%% of its maximum)")
    p.add_argument("--overlap", metavar="FRACTION", type=float, default=0.5,
                   help="Welch segment overlap, 0 ≤ FRACTION < 1 (default 0.5)")
    p.add_argument("--confidence", metavar="LEVEL", type=float, default=0.95,
                   help="level of the PSD confidence bands (default 0.95)")
    add_recording_options(p)
    add_json_option(p)
    add_plot_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Analyse, then write the figure and JSON; returns the exit code."""
    from pamident.io.timeseries import read_timeseries
    from pamident.signals.spectral import analyze

    check_outputs([args.file], [args.json, args.plot])
    check_plot_suffix(args.plot)

    # only the two accelerations are needed: reading no other column keeps a long record fast
    meta, frame = read_timeseries(args.file, require=["platform_acc_mps2", "body_acc_mps2"],
                                  usecols=[], **recording_options(args))
    result = analyze(frame, resolution=args.resolution, weighting=args.weighting,
                     band=args.band, overlap=args.overlap, confidence=args.confidence,
                     inputs=[args.file])
    return emit(args, f"{args.file}:\n{result}",
                document=lambda: {"input": str(args.file), "input_meta": meta,
                                  **result.to_dict()},
                figure=result.plot)
