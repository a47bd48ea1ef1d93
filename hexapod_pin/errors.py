"""The package's exceptions.

Every error raised on purpose by hexapod_pin derives from :class:`HexapodError`. The subclasses also
inherit the matching builtin, so ``except ValueError`` keeps working for callers that do not know us:

=====================  =====================  ===========================================================
exception              builtin                raised for
=====================  =====================  ===========================================================
``InputError``         ``ValueError``         NaN, infinite or out-of-range values, wrong array shapes
``InputTypeError``     ``TypeError``          an argument of the wrong type (also an ``InputError``)
``DesignError``        ``ValueError``         an invalid design (field and value named) or design file
``WorkspaceError``     ``ValueError``         a pose or leg length beyond a stroke or joint-angle limit
``SingularityError``   ``ValueError``         a singular Jacobian or Cardan parameterisation
``ConvergenceError``   ``RuntimeError``       an iteration that did not reach its tolerance
``AssemblyModeError``  ``RuntimeError``       forward kinematics landing in another assembly mode
``SimulationError``    ``RuntimeError``       a simulation that produced non-finite values or cannot go on
``ResultFileError``    ``ValueError``         a file or output folder of the package that cannot be read back
``OutputFileError``    ``OSError``            a file that cannot be written (path a folder, under a file, no
                                              permission); the old file is left untouched
=====================  =====================  ===========================================================
"""

from __future__ import annotations


class HexapodError(Exception):
    """Root of all errors raised by hexapod_pin."""


class InputError(HexapodError, ValueError):
    """An argument has non-finite values, the wrong shape or the wrong type."""


class InputTypeError(InputError, TypeError):
    """An argument has the wrong type (text for a number, a bool for a count, not a design): an
    :class:`InputError` that is also a ``TypeError``."""


class DesignError(HexapodError, ValueError):
    """A design is physically invalid, or a design file cannot be read.

    Attributes:
        field: the design field (``"support.mass"``) or the file's key path (``"bodies.support.mass_kg"``).
        value: the offending value.
    """

    def __init__(self, field: str, value: object, reason: str) -> None:
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"{field} = {value!r}: {reason}")


class WorkspaceError(HexapodError, ValueError):
    """A pose or a set of leg lengths violates a stroke or joint-angle limit.

    Attributes:
        leg: index of the leg (0..5) that violates the limit, or ``None`` for a platform-level limit.
        limit: name of the limit (``"stroke"``, ``"u_joint"``, ``"spherical_joint"``, ``"condition"``).
        value, lower, upper: the violating value and the allowed interval, SI units.
        index: the batch index of the first violating sample, or ``None`` for a single pose.
    """

    def __init__(
        self,
        leg: int | None,
        limit: str,
        value: float,
        lower: float,
        upper: float,
        index: tuple[int, ...] | None = None,
        unit: str = "",
    ) -> None:
        self.leg = leg
        self.limit = limit
        self.value = value
        self.lower = lower
        self.upper = upper
        self.index = index
        where = f"leg {leg}" if leg is not None else "platform"
        at = f" at batch index {index}" if index is not None else ""
        super().__init__(
            f"{where}: {limit} limit violated{at}: {value:.6g} {unit} not in [{lower:.6g}, {upper:.6g}] {unit}"
        )


class SingularityError(HexapodError, ValueError):
    """A configuration is (numerically) singular.

    Attributes:
        kind: ``"cardan"`` (beta = +-90 deg), ``"parallel"`` (J_p singular), or ``"serial"`` (a DOF lost).
        condition_number: the (scaled) condition number of J_p where it applies, else ``nan``.
    """

    def __init__(self, kind: str, message: str, condition_number: float = float("nan")) -> None:
        self.kind = kind
        self.condition_number = condition_number
        super().__init__(f"{kind} singularity: {message}")


class ConvergenceError(HexapodError, RuntimeError):
    """An iteration stopped before reaching its tolerance.

    Attributes:
        iterations: iterations done; residual: the final residual (SI units of the residual).
    """

    def __init__(self, message: str, iterations: int, residual: float) -> None:
        self.iterations = iterations
        self.residual = residual
        super().__init__(f"{message} (after {iterations} iterations, residual {residual:.3e})")


class AssemblyModeError(HexapodError, RuntimeError):
    """Forward kinematics would leave the guess's assembly mode (or converged outside the workspace)."""


class SimulationError(HexapodError, RuntimeError):
    """The simulation produced non-finite values or could not continue; ``.result`` holds what was recorded
    (a :class:`~hexapod_pin.simulation.results.SimulationResult`, or ``None``)."""

    def __init__(self, message: str, result: object | None = None) -> None:
        self.result = result
        super().__init__(message)


class ResultFileError(HexapodError, ValueError):
    """A file or output folder the package wrote cannot be read back: missing, truncated, foreign or stale.

    Attributes:
        path: the file or folder; reason: what is wrong with it.
    """

    def __init__(self, path: object, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: {reason}")


class OutputFileError(HexapodError, OSError):
    """A file cannot be written: its path is a folder or lies under a regular file, or the folder is not writable.
    The old file, if any, is untouched.

    Attributes:
        path: the file; reason: why it cannot be written.
    """

    def __init__(self, path: object, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: cannot write: {reason}")
