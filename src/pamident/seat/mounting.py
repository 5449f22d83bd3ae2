"""How the two muscles are mounted on the seat: their pre-contraction with the seat centred.

The paper gives the muscles' rest length lm0 but not the length at which they sit when the
suspension is centred. Mounted at lm0, the muscle on the stretched side would be longer
than its rest length for half of the stroke, where the identified force law pulls more than
an ideal McKibben cylinder through the same braid could (40 % more at +20 mm for the
shipped muscle): no real muscle does. The seat therefore mounts them pre-contracted by
ε0, each at the centred length

    lc = lm0·(1 − ε0),     l1 = lc − z (muscle 1, pulls forward),     l2 = lc + z,

and every part of pamident that turns z into muscle lengths on the seat uses these lengths
— the simulator's forward model and its controller's inverse (one gain table,
:func:`pamident.seat.plant.gain_table`), the pressure maps, the firmware's constants and
the air power. The default ε0 = 0.133 is *inferred from the paper's text*: it is the
calibrated value of ``docs/model/calibration.md`` (its record is
``pamident/paper/calibration.json``, and ``tests/test_calibration.py`` keeps the two equal).

Force data are a different matter: :meth:`pamident.muscle.models.Muscle.lengths` keeps z
measured from the rest length (a rig test, ``docs/formats.md#pam-forces-csv``). For the
exponential law a mounting ε0 is indistinguishable from ηm → ηm + ε0 in force-versus-z data
recorded *on* the seat, so such data either state their mounting or let ηm absorb it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pamident.params import ParamSet, param

__all__ = ["Mounting", "CALIBRATED_CONTRACTION"]

#: Mounting pre-contraction of the default seat [-], inferred from the paper's text
#: (docs/model/calibration.md): optimum 0.1335 inside the physical range 0.0863–0.162,
#: rounded to three digits.
CALIBRATED_CONTRACTION = 0.133


@dataclass(frozen=True)
class Mounting(ParamSet):
    """Mounting of the antagonistic muscles on the seat.

    Parameters
    ----------
    contraction : float
        Pre-contraction ε0 of each muscle with the seat centred [-]: the centred length
        is lm0·(1 − ε0). Default :data:`CALIBRATED_CONTRACTION`, inferred from the paper's
        text (docs/model/calibration.md); 0 mounts the muscles at their rest length.

    Examples
    --------
    >>> from pamident.muscle.models import Muscle
    >>> m = Mounting()
    >>> m.contraction
    0.133
    >>> l1, l2 = m.lengths(Muscle(), 0.01)
    >>> round(float(l1), 5), round(float(l2), 5)
    (0.20675, 0.22675)
    >>> Mounting(contraction=0.0).centre_length(Muscle())
    0.25
    """

    family = "mounting"
    what = "mounting parameter"

    contraction: float = param(
        CALIBRATED_CONTRACTION, "1", symbol="ε0", min=0.0, max=0.5,
        description="pre-contraction of each muscle with the seat centred, lc = lm0·(1 − ε0); "
                    "inferred from the paper's text (docs/model/calibration.md)")

    def centre_length(self, muscle) -> float:
        """Length of each muscle with the seat centred, lm0·(1 − ε0) [m].

        Parameters
        ----------
        muscle : pamident.muscle.models.Muscle
            The muscle (its rest length lm0).
        """
        return float(muscle.geometry.l_m0) * (1.0 - self.contraction)

    def lengths(self, muscle, z):
        """Lengths (l1, l2) [m] of muscle 1 (pulls forward) and muscle 2 on the seat.

        Parameters
        ----------
        muscle : pamident.muscle.models.Muscle
            The muscle (its rest length lm0).
        z : array_like
            Suspension displacement, body minus platform [m].

        Returns
        -------
        l1, l2 : ndarray
            lc − z and lc + z, lc = lm0·(1 − ε0).
        """
        z = np.asarray(z, dtype=float)
        centre = self.centre_length(muscle)
        return centre - z, centre + z
