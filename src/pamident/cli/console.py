"""Console text that any terminal can show.

pamident's messages use SI symbols (m/s², N·s/m, µs, ≥, βm). A console whose encoding
cannot represent them — Windows redirecting output in cp1252 or cp850, a C locale, a
pipe declared ASCII — would make ``print`` raise ``UnicodeEncodeError`` half-way through
a result. :func:`configure_streams` installs an error handler on stdout and stderr that
writes an ASCII spelling instead (``m/s^2``, ``N*s/m``, ``us``, ``>=``, ``beta``), and
``?`` for anything else, so a command never dies on its own output.
"""

from __future__ import annotations

import codecs
import sys

__all__ = ["ASCII_FALLBACK", "ascii_fallback", "configure_streams", "HANDLER"]

#: Name of the registered codec error handler.
HANDLER = "pamident-ascii"

#: ASCII spellings of the characters pamident prints.
ASCII_FALLBACK = {
    "²": "^2", "³": "^3", "⁴": "^4", "¹": "^1", "½": "1/2", "¼": "1/4", "·": "*", "×": "x",
    "µ": "u", "μ": "mu", "β": "beta", "η": "eta", "ν": "nu", "α": "alpha", "τ": "tau",
    "ω": "omega", "π": "pi", "σ": "sigma", "χ": "chi", "Δ": "Delta", "δ": "delta",
    "≥": ">=", "≤": "<=", "≠": "!=", "≈": "~", "±": "+/-", "→": "->", "←": "<-", "↔": "<->",
    "−": "-", "–": "-", "—": "-", "…": "...", "‘": "'", "’": "'", "“": '"', "”": '"',
    "°": " deg", "√": "sqrt", "∞": "inf", "§": "S", "ε": "eps", "γ": "gamma", "λ": "lambda",
    "ẋ": "xdot", "ż": "zdot", "̇": "", "•": "*", "✓": "ok", "✗": "x",
}


def ascii_fallback(error: UnicodeError):
    """Codec error handler: an ASCII spelling of what the console cannot encode.

    Parameters
    ----------
    error : UnicodeEncodeError
        The error raised by the stream's encoder.
    """
    if not isinstance(error, UnicodeEncodeError):
        raise error
    bad = error.object[error.start:error.end]
    return "".join(ASCII_FALLBACK.get(ch, "?") for ch in bad), error.end


codecs.register_error(HANDLER, ascii_fallback)


def configure_streams(*streams) -> None:
    """Make ``streams`` (default stdout and stderr) fall back to ASCII spellings.

    Parameters
    ----------
    *streams : io.TextIOWrapper
        Text streams to reconfigure; streams without ``reconfigure`` are left alone.
    """
    for stream in streams or (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is None:
            continue
        try:
            reconfigure(errors=HANDLER)
        except (ValueError, OSError):  # a closed or detached stream
            pass
