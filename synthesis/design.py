"""H-infinity designs from a YAML weights file.

A weights file says which plant to design for, the nominal damper of the
design model, which plant inputs are disturbed (and how the disturbances are
shaped), which plant outputs are penalized (and by which weights), and which
plant outputs the controller measures (and with what noise). Example (the
shipped ``synthesis/designs/quarter_car.yaml`` is commented in full)::

    plant: {kind: quarter_car}
    nominal_damping: 5000             # c_nom [N s/m]
    disturbances:
      - input: x_r                    # road displacement, from white road velocity
        weight: {integrator: {gain: 0.05, corner: 0.6}}
    performance:
      - output: a_s
        weight: {absorbed_power: {gain: 1.0}}
      - output: u                     # the control force itself, dearer above 300 rad/s
        weight: {makeweight: {dcgain: 1.0e-4, crossover: [300, 2.5e-4], hfgain: 5.0e-3, order: 1}}
    measurements:
      - output: v_def
        noise: {constant: 0.01}

Weight specs (exactly one key): ``{makeweight: {dcgain, crossover, hfgain,
order}}`` (``crossover`` a frequency [rad/s] or ``[freq, mag]``),
``{constant: g}`` (or a bare number), ``{tf: {num, den}}``, ``{integrator:
{gain, corner}}``, ``{wk: {gain}}``, ``{absorbed_power: {gain}}``; see
:mod:`synthesis.weights`.

Signals are named as in the plant (``docs/architecture.md``). For a vehicle,
``output: v_def, corners: all`` (or a list such as ``[1L, 1R]``) expands to
``v_def_1L, v_def_1R, ...``, one channel per corner with the same weight.

The generalized plant P (:func:`build_generalized_plant`) has the partition of
MATLAB's ``hinfsyn``: inputs ``[w; u]`` with ``w`` = the disturbance inputs
(``w_<plant input>``) then the measurement-noise inputs (``n_<measured
output>``), ``u`` = the damper-force inputs of the plant (K's outputs);
outputs ``[z; y]`` with ``z`` = the weighted performance outputs
(``z_<signal>``) and ``y`` = the measured plant outputs plus weighted noise,
named like the plant outputs (K's inputs). Disturbances enter the plant
through their weights; a road input without a disturbance entry is held at
zero. The design model is ``plant.linear_model(c_nom)``: the control input
``u`` is a force added to the nominal damper, and the simulation realizes
``c = clip(c_nom + u / v_def, c_min, c_max)`` (DESIGN.md §3).

:func:`load_design` raises :class:`DesignFileError` (a ``ValueError``) whose
message starts with the path of the offending field, e.g.
``performance[2].weight.makeweight.dcgain: ...``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import control
import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from plants import QuarterCar
from plants.multi_axle import MultiAxleVehicle
from plants.validation import field_path, unique_key_loader, yaml_problem
from synthesis import weights as weight_functions

__all__ = [
    "Design",
    "DesignFileError",
    "DesignSpec",
    "GeneralizedPlant",
    "build_generalized_plant",
    "interconnect_lti",
    "design_from_dict",
    "load_design",
    "shipped_design",
    "shipped_designs",
    "synthesize",
]


class DesignFileError(ValueError):
    """A weights file (or dict) that does not describe a valid design.

    Attributes
    ----------
    field : str
        Path of the offending field, e.g. ``"performance[2].weight.makeweight.dcgain"``
        (empty for the whole document).
    source : str
        Where the design came from (a file path or ``"<dict>"``).
    """

    def __init__(self, field: str, message: str, source: str = "") -> None:
        self.field = field
        self.source = source
        self.message = message
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field}: {message}" if field else f"{where}{message}")


# ----------------------------------------------------------------------------- weights
def _as_number(value: Any) -> float:
    """A YAML number as float. PyYAML reads ``1e-4`` (no dot) as a string, so numeric strings count."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"not a number: {value!r}")
    return float(value)  # ValueError for a non-numeric string


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class MakeweightSpec(_Strict):
    """Arguments of :func:`synthesis.weights.makeweight` (continuous time)."""

    dcgain: float = Field(description="Gain at DC (absolute units).")
    crossover: float | tuple[float, float] = Field(
        description="Frequency [rad/s] where |W| = 1, or [freq, mag] with |W(j freq)| = mag.")
    hfgain: float = Field(description="Gain at infinite frequency (absolute units).")
    order: int = Field(1, ge=1, le=8, description="Number of poles and zeros (Butterworth pattern).")

    @field_validator("crossover", mode="before")
    @classmethod
    def _crossover(cls, value: Any) -> float | tuple[float, float]:
        try:
            if isinstance(value, (list, tuple)) and len(value) == 2:
                return (_as_number(value[0]), _as_number(value[1]))
            return _as_number(value)
        except ValueError:
            raise ValueError(f"must be a frequency [rad/s] or a pair [freq, mag], got {value!r}") from None

    @model_validator(mode="after")
    def _check(self) -> MakeweightSpec:
        self.build()  # raises ValueError naming the argument
        return self

    def build(self) -> control.TransferFunction:
        return weight_functions.makeweight(self.dcgain, self.crossover, self.hfgain, order=self.order)


class TransferFunctionSpec(_Strict):
    """Arguments of :func:`synthesis.weights.transfer_function`."""

    num: list[float] = Field(min_length=1, description="Numerator coefficients, highest power first.")
    den: list[float] = Field(min_length=1, description="Denominator coefficients, highest power first.")

    @model_validator(mode="after")
    def _check(self) -> TransferFunctionSpec:
        self.build()
        return self

    def build(self) -> control.TransferFunction:
        return weight_functions.transfer_function(self.num, self.den)


class GainSpec(_Strict):
    """A positive multiplier of a fixed filter (Wk, absorbed power)."""

    gain: float = Field(1.0, gt=0, allow_inf_nan=False, description="Multiplier of the filter.")


class IntegratorSpec(_Strict):
    """Arguments of :func:`synthesis.weights.integrator`: ``gain / (s + corner)``."""

    gain: float = Field(gt=0, allow_inf_nan=False, description="High-frequency gain of s W(s).")
    corner: float = Field(gt=0, allow_inf_nan=False, description="Pole frequency [rad/s].")


_WEIGHT_KINDS = ("makeweight", "constant", "tf", "integrator", "wk", "absorbed_power")


class WeightSpec(_Strict):
    """One weight: exactly one of the keys below (a bare number means ``constant``)."""

    makeweight: MakeweightSpec | None = None
    constant: float | None = Field(None, allow_inf_nan=False)
    tf: TransferFunctionSpec | None = None
    integrator: IntegratorSpec | None = None
    wk: GainSpec | None = None
    absorbed_power: GainSpec | None = None

    @model_validator(mode="before")
    @classmethod
    def _bare_number_is_constant(cls, data: Any) -> Any:
        if isinstance(data, (int, float)) and not isinstance(data, bool):
            return {"constant": data}
        if not isinstance(data, (dict, WeightSpec)):
            raise ValueError(f"a weight must be a number or a mapping with one of {', '.join(_WEIGHT_KINDS)}; "
                             f"got {data!r}")
        return data

    @model_validator(mode="after")
    def _exactly_one(self) -> WeightSpec:
        given = [kind for kind in _WEIGHT_KINDS if getattr(self, kind) is not None]
        if len(given) != 1:
            raise ValueError(f"a weight needs exactly one of {', '.join(_WEIGHT_KINDS)}; got "
                             f"{', '.join(given) if given else 'none'}")
        return self

    @property
    def kind(self) -> str:
        return next(kind for kind in _WEIGHT_KINDS if getattr(self, kind) is not None)

    def build(self) -> control.TransferFunction:
        """The weight as a SISO transfer function."""
        kind = self.kind
        if kind == "constant":
            return weight_functions.constant(self.constant)
        if kind == "integrator":
            return weight_functions.integrator(self.integrator.gain, self.integrator.corner)
        if kind == "wk":
            return weight_functions.wk_weight(self.wk.gain)
        if kind == "absorbed_power":
            return weight_functions.absorbed_power_weight(self.absorbed_power.gain)
        return getattr(self, kind).build()


# ----------------------------------------------------------------------------- signals
Corners = Literal["all"] | list[str] | None


Norm = Literal["hinf", "h2", "peak"]


class _ChannelSpec(_Strict):
    corners: Corners = Field(None, description="For a per-corner quantity: 'all' or a list of corner names.")

    @field_validator("corners")
    @classmethod
    def _nonempty(cls, value: Corners) -> Corners:
        if isinstance(value, list) and not value:
            raise ValueError("corners must be 'all' or a non-empty list of corner names")
        return value


class DisturbanceSpec(_ChannelSpec):
    """An exogenous input into a plant input (a road displacement, or a force)."""

    input: str = Field(description="Plant input name (x_r, x_r_1L, u_2R, ...) or per-corner base name with corners.")
    weight: WeightSpec = Field(description="Shaping filter from the unit white input to the plant input.")


class PerformanceSpec(_ChannelSpec):
    """A penalized output: a plant output or the control force ``u``, through a weight."""

    output: str = Field(description="Plant output (a_s, x_def_1L, a_heave, ...) or control force u / u_1L.")
    weight: WeightSpec
    name: str | None = Field(None, description="Name of the z channel (default z_<signal>); one signal only.")
    norm: Norm | list[Norm] = Field(
        "hinf", description="Performance channel(s) this output belongs to: hinf, h2, peak (generalized H2), "
                            "or a list of them; anything but hinf needs an `objective` section.")

    @field_validator("norm")
    @classmethod
    def _norms(cls, value: Any) -> Any:
        if isinstance(value, list) and (not value or len(set(value)) != len(value)):
            raise ValueError("must be one of hinf, h2, peak or a non-empty list of distinct ones")
        return value

    @property
    def norms(self) -> tuple[str, ...]:
        return tuple(self.norm) if isinstance(self.norm, list) else (self.norm,)


class ObjectiveSpec(_Strict):
    """Mixed H2 / H-infinity / peak design (synthesis.h2hinfsyn): one channel per norm tag
    of the performance entries (z = the entries carrying the tag), minimizing the weighted
    squared norms under the bounds."""

    minimize: dict[Norm, float] = Field(default_factory=dict,
                                        description="Weight (>= 0) of each channel's squared norm.")
    bounds: dict[Norm, float] = Field(default_factory=dict, description="Constraint norm <= level (> 0).")
    inputs: dict[Norm, list[str]] = Field(
        default_factory=dict, description="Disturbances driving a channel: disturbance `input` names "
                                          "(x_r, ...) or noises n_<measured output>; default all.")

    @field_validator("minimize", "bounds")
    @classmethod
    def _levels(cls, value: dict, info) -> dict:
        for key, level in value.items():
            strict = info.field_name == "bounds"
            if isinstance(level, bool) or not isinstance(level, (int, float)) or not math.isfinite(level) \
                    or level < 0 or (strict and level == 0):
                raise DesignFileError(f"objective.{info.field_name}.{key}",
                                      f"must be a finite number {'> 0' if strict else '>= 0'}, got {level!r}")
        return value


class MeasurementSpec(_ChannelSpec):
    """A measured plant output (an input of the controller) with additive weighted noise."""

    output: str = Field(description="Plant output name, or per-corner base name with corners.")
    noise: WeightSpec = Field(description="Shaping filter of the sensor noise (unit white input).")


# ----------------------------------------------------------------------------- plant
PLANT_KINDS = ("quarter_car", "six_axle", "multi_axle")


class PlantSpec(_Strict):
    """Which plant to design for.

    ``quarter_car``: the paper's quarter car (:meth:`plants.QuarterCar.paper`)
    with ``parameters`` overriding its fields. ``six_axle``: the paper's
    6-axle vehicle (:meth:`plants.MultiAxleVehicle.paper_six_axle`) with
    overrides. ``multi_axle``: a :class:`plants.MultiAxleVehicle` given in
    full by ``parameters``.
    """

    kind: Literal["quarter_car", "six_axle", "multi_axle"]
    parameters: dict[str, Any] = Field(default_factory=dict)

    def build(self) -> QuarterCar | MultiAxleVehicle:
        """The plant object; raises :class:`DesignFileError` at ``plant.parameters...``."""
        if self.kind == "quarter_car":
            base, cls = QuarterCar.paper(), QuarterCar
        elif self.kind == "six_axle":
            base, cls = MultiAxleVehicle.paper_six_axle(), MultiAxleVehicle
        else:
            base, cls = None, MultiAxleVehicle
        valid = [f.name for f in dataclasses.fields(cls)]
        for key in self.parameters:
            if key not in valid:
                raise DesignFileError(f"plant.parameters.{key}",
                                      f"unknown parameter of {self.kind}; valid: {', '.join(valid)}")
        if base is None:
            missing = [f.name for f in dataclasses.fields(cls)
                       if f.default is dataclasses.MISSING and f.name not in self.parameters]
            if missing:
                raise DesignFileError("plant.parameters", f"multi_axle needs {', '.join(missing)}")
        try:
            return cls(**self.parameters) if base is None else dataclasses.replace(base, **self.parameters)
        except (ValueError, TypeError) as error:
            message = str(error)
            field = next((key for key in self.parameters if message.startswith(key)), None)
            raise DesignFileError(f"plant.parameters.{field}" if field else "plant.parameters", message) from None


# ----------------------------------------------------------------------------- design
class DesignSpec(_Strict):
    """A whole weights file. Unknown keys anywhere raise."""

    name: str = Field("hinf_design", description="Label of the design.")
    description: str = Field("", description="Free text.")
    plant: PlantSpec
    nominal_damping: float | list[float] = Field(
        description="c_nom [N s/m] of the design model: scalar or one per corner, >= 0.")
    disturbances: list[DisturbanceSpec] = Field(min_length=1)
    performance: list[PerformanceSpec] = Field(min_length=1)
    measurements: list[MeasurementSpec] = Field(min_length=1)
    structure: Literal["full", "mirror"] = Field(
        "full", description="'full': one LMI (synthesis.hinfsyn); 'mirror': a left/right symmetric vehicle "
                            "solved as two exact halves (synthesis.symmetry.hinfsyn_mirror).")
    solver: dict[str, Any] = Field(default_factory=dict,
                                   description="Options passed to the solver of `structure` (keyword arguments).")
    objective: ObjectiveSpec | None = Field(
        None, description="Mixed H2/H-infinity objective (synthesis.h2hinfsyn); absent: plain H-infinity.")

    @model_validator(mode="after")
    def _objective_matches_tags(self) -> "DesignSpec":
        tags: dict[str, int] = {}
        for index, entry in enumerate(self.performance):
            for tag in entry.norms:
                tags.setdefault(tag, index)
        if self.objective is None:
            for tag, index in tags.items():
                if tag != "hinf":
                    raise DesignFileError(f"performance[{index}].norm", f"norm {tag!r} needs an `objective` "
                                          f"section (objective.minimize / objective.bounds)")
            return self
        if self.structure != "full":
            raise DesignFileError("objective", "a mixed objective needs structure: full "
                                  f"(got {self.structure!r})")
        for part in ("minimize", "bounds", "inputs"):
            for tag in getattr(self.objective, part):
                if tag not in tags:
                    raise DesignFileError(f"objective.{part}.{tag}", f"no performance entry has norm {tag!r}")
        for tag, index in tags.items():
            if self.objective.minimize.get(tag, 0) == 0 and tag not in self.objective.bounds:
                raise DesignFileError(f"objective", f"the {tag} channel (performance[{index}] ...) is neither "
                                      f"minimized nor bounded: add objective.minimize.{tag} or "
                                      f"objective.bounds.{tag}")
        return self

    @field_validator("nominal_damping", mode="before")
    @classmethod
    def _nonnegative(cls, value: Any) -> float | list[float]:
        values = value if isinstance(value, list) else [value]
        try:
            numbers = [_as_number(v) for v in values]
        except ValueError:
            numbers = []
        if not numbers or any(not math.isfinite(v) or v < 0 for v in numbers):
            raise ValueError(f"must be a finite number >= 0 or a non-empty list of them [N s/m], got {value!r}")
        return numbers if isinstance(value, list) else numbers[0]


def _solver_function(structure: str):
    """The synthesis routine of a ``structure``: ``hinfsyn``, ``synthesis.symmetry.hinfsyn_mirror``,
    or ``synthesis.h2hinfsyn`` for ``"mixed"`` (a file with an ``objective``)."""
    if structure == "mixed":
        from synthesis.mixed import h2hinfsyn

        return h2hinfsyn
    if structure == "mirror":
        from synthesis.symmetry import hinfsyn_mirror

        return hinfsyn_mirror
    from synthesis.hinfsyn import hinfsyn

    return hinfsyn


def hinfsyn_option_names(structure: str = "full") -> tuple[str, ...]:
    """Keyword options of the solver of ``structure`` (what a ``solver:`` section may hold).

    ``"full"``: :func:`synthesis.hinfsyn`; ``"mirror"``:
    :func:`synthesis.symmetry.hinfsyn_mirror` (its ``plant`` argument is
    supplied by :func:`synthesize`).
    """
    import inspect

    parameters = inspect.signature(_solver_function(structure)).parameters.values()
    return tuple(p.name for p in parameters if p.kind is inspect.Parameter.KEYWORD_ONLY
                 and p.name not in ("plant", "channels"))


@dataclass(frozen=True)
class _Channel:
    """One expanded channel: the plant signal, its weight and where it came from."""

    signal: str
    weight: control.TransferFunction
    path: str
    name: str
    explicit_name: bool = False
    norms: tuple[str, ...] = ("hinf",)


#: Arguments of the weight constructors, which their ValueError messages start with.
_ARGUMENT_NAMES = frozenset({"dcgain", "hfgain", "crossover", "order", "num", "den", "gain", "corner"})


_TYPE_TAGS = frozenset({"float", "int", "str", "bool", "list", "dict", "tuple", "none"})


def _first_error(error: ValidationError, source: str) -> DesignFileError:
    details = error.errors(include_url=False)
    # For the weight union-like model, pydantic reports one error per branch; keep the first, most specific.
    # An unknown key first: a misspelt key ("dcgian") also makes its correct one missing, and the
    # unknown key is the one the user has to see.
    details = sorted(details, key=lambda d: d["type"] != "extra_forbidden")
    first = details[0]
    # a validator that knows the field path raised a DesignFileError: keep its path
    original = (first.get("ctx") or {}).get("error")
    if isinstance(original, DesignFileError):
        return DesignFileError(original.field, original.message, source)
    # Drop the member tags pydantic puts in the location of a union's errors ("float", "tuple[float, float]").
    loc = [part for part in first["loc"] if not (isinstance(part, str) and (part in _TYPE_TAGS or "[" in part))]
    message = first["msg"].removeprefix("Value error, ")
    # Checks that span a model (e.g. makeweight's argument checks) name their argument first: point at it.
    argument = message.split(" ", 1)[0]
    if first["type"] == "value_error" and argument in _ARGUMENT_NAMES:
        loc.append(argument)
    if first["type"] == "extra_forbidden":
        message = "unknown key"
    elif first["type"] == "missing":
        message = "required field is missing"
    more = f" (and {len(details) - 1} more problem{'s' if len(details) > 2 else ''})" if len(details) > 1 else ""
    return DesignFileError(field_path(loc), message + more, source)


def design_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> DesignSpec:
    """Validate a design given as a dict (what :func:`load_design` reads from YAML).

    Parameters
    ----------
    data : mapping
        The document.
    source : str
        Label used in error messages.

    Raises
    ------
    DesignFileError
        Naming the path of the first offending field.
    """
    if not isinstance(data, Mapping):
        raise DesignFileError("", f"a design must be a mapping, got {type(data).__name__}", source)
    try:
        spec = DesignSpec.model_validate(dict(data))
    except ValidationError as error:
        raise _first_error(error, source) from None
    try:
        _resolve(spec)  # plant parameters and signal names
    except DesignFileError as error:
        raise DesignFileError(error.field, error.message, source) from None
    return spec


#: Folder of the weights files shipped with the package.
DESIGNS_FOLDER = Path(__file__).resolve().parent / "designs"


def shipped_designs() -> tuple[str, ...]:
    """Names of the shipped weights files (``synthesis/designs/<name>.yaml``)."""
    return tuple(sorted(path.stem for path in DESIGNS_FOLDER.glob("*.yaml")))


def shipped_design(name: str) -> Path:
    """Path of a shipped weights file, e.g. ``shipped_design("quarter_car")``.

    Raises
    ------
    ValueError
        If there is no such file; the message lists the shipped ones.
    """
    path = DESIGNS_FOLDER / f"{name}.yaml"
    if not isinstance(name, str) or "/" in name or not path.is_file():
        raise ValueError(f"name must be one of the shipped designs ({', '.join(shipped_designs())}), got {name!r}")
    return path


def load_design(path: str | Path) -> DesignSpec:
    """Read and validate a YAML weights file.

    Parameters
    ----------
    path : str or Path
        The file.

    Raises
    ------
    DesignFileError
        If the file cannot be read or parsed, or does not describe a valid
        design; the message names the path of the field.
    """
    text = _read_text(path)
    return _parse(text, str(path))


def _read_text(path: str | Path) -> str:
    # Bytes decoded as is (no newline translation), so the text hashes like the file.
    try:
        return Path(path).read_bytes().decode("utf-8")
    except OSError as error:
        raise DesignFileError("", f"cannot read the weights file: {error.strerror or error}", str(path)) from None
    except UnicodeDecodeError as error:
        raise DesignFileError("", f"the weights file is not UTF-8 text: {error}", str(path)) from None


def _parse(text: str, source: str) -> DesignSpec:
    try:
        data = yaml.load(text, Loader=unique_key_loader())  # noqa: S506 - a SafeLoader; duplicate keys refused
    except yaml.YAMLError as error:
        raise DesignFileError("", f"not valid YAML: {yaml_problem(error)}", source) from None
    return design_from_dict(data if data is not None else {}, source)


# ----------------------------------------------------------------------------- expansion
@dataclass(frozen=True)
class _Resolved:
    plant: QuarterCar | MultiAxleVehicle
    c_nom: float | np.ndarray
    disturbances: tuple[_Channel, ...]
    performance: tuple[_Channel, ...]
    measurements: tuple[_Channel, ...]


def _expand(plant, base: str, corners: Corners, valid: Sequence[str], path: str, field: str) -> list[str]:
    """Full signal names of one spec entry, checked against ``valid``."""
    if corners is None:
        if base in valid:
            return [base]
        per_corner = [name for name in valid if name.startswith(base + "_")
                      and name[len(base) + 1:] in plant.corners]
        hint = (f"; {base!r} is per-corner: add 'corners: all' or a list of {', '.join(plant.corners)}"
                if per_corner else "")
        raise DesignFileError(f"{path}.{field}", f"unknown signal {base!r}{hint}; valid: {', '.join(valid)}")
    wanted = list(plant.corners) if corners == "all" else corners
    for index, corner in enumerate(wanted):
        if corner not in plant.corners:
            where = f"{path}.corners" + ("" if corners == "all" else f"[{index}]")
            raise DesignFileError(where, f"unknown corner {corner!r}; valid: {', '.join(plant.corners) or chr(34) * 2}")
    names = [base if corner == "" else f"{base}_{corner}" for corner in wanted]
    for name in names:
        if name not in valid:
            raise DesignFileError(f"{path}.{field}",
                                  f"{base!r} is not a per-corner signal of this plant (no {name!r}); "
                                  f"valid: {', '.join(valid)}")
    return names


def _check_options(options: Mapping[str, Any], where: str, structure: str = "full") -> None:
    valid = hinfsyn_option_names(structure)
    for key in options:
        if key not in valid:
            raise DesignFileError(f"{where}.{key}" if where else str(key),
                                  f"unknown hinfsyn option; valid: {', '.join(valid)}")


def _structure(spec: DesignSpec) -> str:
    return "mixed" if spec.objective is not None else spec.structure


def _resolve(spec: DesignSpec) -> _Resolved:
    _check_options(spec.solver, "solver", _structure(spec))
    plant = spec.plant.build()
    model_outputs = list(plant.linear_model(0.0).output_labels)
    inputs = list(plant.road_inputs) + list(plant.force_inputs)
    forces = list(plant.force_inputs)

    if isinstance(spec.nominal_damping, list):
        if len(spec.nominal_damping) != plant.n_corners:
            raise DesignFileError("nominal_damping", f"needs one value per corner ({plant.n_corners}: "
                                  f"{', '.join(plant.corners)}), got {len(spec.nominal_damping)}")
        c_nom: float | np.ndarray = np.asarray(spec.nominal_damping, dtype=float)
        if plant.n_corners == 1:
            c_nom = float(c_nom[0])
    else:
        c_nom = float(spec.nominal_damping)

    disturbances, performance, measurements = [], [], []
    for index, entry in enumerate(spec.disturbances):
        path = f"disturbances[{index}]"
        weight = entry.weight.build()
        for name in _expand(plant, entry.input, entry.corners, inputs, path, "input"):
            disturbances.append(_Channel(name, weight, path, f"w_{name}"))
    for index, entry in enumerate(spec.performance):
        path = f"performance[{index}]"
        weight = entry.weight.build()
        names = _expand(plant, entry.output, entry.corners, model_outputs + forces, path, "output")
        if entry.name is not None and len(names) != 1:
            raise DesignFileError(f"{path}.name", f"a name needs a single signal, this entry has {len(names)}")
        for name in names:
            performance.append(_Channel(name, weight, path, entry.name or f"z_{name}", entry.name is not None,
                                        entry.norms))
    for index, entry in enumerate(spec.measurements):
        path = f"measurements[{index}]"
        weight = entry.noise.build()
        for name in _expand(plant, entry.output, entry.corners, model_outputs, path, "output"):
            measurements.append(_Channel(name, weight, path, name))

    _require_unique(disturbances, "input", "disturbance on")
    _require_unique(measurements, "output", "measurement of")
    seen: dict[str, tuple[str, bool]] = {name: ("measurements", False) for name in (m.name for m in measurements)}
    for channel in performance:
        explicit = channel.explicit_name
        if channel.name in seen:
            first_path, first_explicit = seen[channel.name]
            # Point at the entry whose explicit `name` clashes, else at the second `output`.
            field = (f"{channel.path}.name" if explicit else
                     f"{first_path}.name" if first_explicit else f"{channel.path}.output")
            raise DesignFileError(field, f"the output name {channel.name!r} is used twice "
                                         f"({first_path} and {channel.path}); give one entry another 'name'")
        seen[channel.name] = (channel.path, explicit)
    return _Resolved(plant, c_nom, tuple(disturbances), tuple(performance), tuple(measurements))


def _require_unique(channels: list[_Channel], field: str, what: str) -> None:
    seen: dict[str, str] = {}
    for channel in channels:
        if channel.signal in seen:
            raise DesignFileError(f"{channel.path}.{field}",
                                  f"second {what} {channel.signal!r} (first in {seen[channel.signal]})")
        seen[channel.signal] = channel.path


# ----------------------------------------------------------------------------- generalized plant
@dataclass(frozen=True)
class GeneralizedPlant:
    """The weighted interconnection handed to ``hinfsyn``.

    Attributes
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]`` and outputs ``[z; y]`` (MATLAB /
        python-control partition: the last ``ncon`` inputs are the controls,
        the last ``nmeas`` outputs the measurements), with named signals.
    nmeas : int
        Number of measurements (controller inputs).
    ncon : int
        Number of controls (controller outputs).
    design_model : control.StateSpace
        ``plant.linear_model(c_nom)``.
    plant : QuarterCar or MultiAxleVehicle
        The plant object.
    measurements : tuple of str
        Measured plant outputs, in the order of K's inputs.
    controls : tuple of str
        Damper-force inputs of the design model, in the order of K's outputs.
    c_nom : float or ndarray
        Nominal damping of the design model [N s/m] (per corner for a vehicle).
    disturbances : tuple of str
        Names of the ``w`` inputs of P (disturbances, then noises).
    performance : tuple of str
        Names of the ``z`` outputs of P.
    performance_norms : tuple of tuple of str
        Norm tags of each ``z`` output (``("hinf",)`` unless the file tags it).
    """

    P: control.StateSpace
    nmeas: int
    ncon: int
    design_model: control.StateSpace
    plant: QuarterCar | MultiAxleVehicle
    measurements: tuple[str, ...]
    controls: tuple[str, ...]
    c_nom: float | np.ndarray
    disturbances: tuple[str, ...]
    performance: tuple[str, ...]
    performance_norms: tuple[tuple[str, ...], ...] = ()


def _named(weight: control.TransferFunction, name: str) -> control.StateSpace:
    """A SISO weight as a state space with input ``in`` and output ``out``."""
    system = control.ss(weight)
    return control.ss(system.A, system.B, system.C, system.D, inputs=["in"], outputs=["out"], name=name,
                      states=[f"x{i}" for i in range(system.nstates)])


def interconnect_lti(blocks: Sequence[control.StateSpace], *, connections: Sequence[Sequence[str]],
                     inplist: Sequence[str | Sequence[str]], outlist: Sequence[str | Sequence[str]],
                     inputs: Sequence[str], outputs: Sequence[str], name: str) -> control.StateSpace:
    """:func:`control.interconnect` of state-space blocks, its numbers computed at once.

    python-control 0.10 builds an interconnection of linear blocks (``LinearICSystem``)
    by linearizing it numerically (``InterconnectedSystem.linearize(0, 0)``): a forward
    difference with step ``eps = 1e-6`` for every state and every input, each one
    propagating the signal vector through every block in a fixed-point loop, twice (for
    the state derivative and for the output). For the 6-axle plant (75 blocks, 93
    differences) that was 0.24-0.32 s of the design. This does the same arithmetic for
    all the differences at once: the vectors become the columns of one matrix, each
    block's ``C x + D u`` and ``A x + B u`` one matrix product, the same fixed-point
    loop (stopping when the block inputs repeat), the same division by ``eps``.

    Why not exact state-space algebra (:func:`control.append` and
    :meth:`control.StateSpace.feedback`)? It gives the same P to 1e-17 relative, but
    the LMI synthesis downstream does not return the same controller for a P that
    differs in the last bit: one ulp in one entry of the quarter car's A changed its
    K by 9 % (a flat optimum of the coupling-margin solve; measured on main), so a
    different P of the same accuracy would change every shipped controller.

    Each entry here is computed as in python-control (a block's product of a matrix
    and the perturbation has one nonzero term in every shipped design, so it is the
    same rounded product whether BLAS forms it as a matrix-vector or a matrix-matrix
    product): the same A, B, C, D bit for bit on every shipped design (tested), in
    python-control's state order and with its state names (``<block>_<state>``).

    Only the subset of :func:`control.interconnect`'s signal specs used by
    :func:`build_generalized_plant` is accepted: every spec is ``"<block>.<signal>"``
    (unit gain); ``connections`` are ``[input, output, output, ...]`` (the input is the
    sum of the outputs); an ``inplist`` entry is one spec or a list of specs (one
    external input driving several block inputs); an ``outlist`` entry is one block
    output or a list of them (their sum). Like python-control it raises
    ``RuntimeError`` on an algebraic loop.
    """
    eps = 1e-6      # python-control's default linearization step
    index = {block.name: k for k, block in enumerate(blocks)}
    in_offset = np.cumsum([0] + [block.ninputs for block in blocks])
    out_offset = np.cumsum([0] + [block.noutputs for block in blocks])
    state_offset = np.cumsum([0] + [block.nstates for block in blocks])

    def locate(spec: str, kind: str) -> int:
        block_name, _, signal = spec.partition(".")
        block = blocks[index[block_name]]
        table = block.input_index if kind == "input" else block.output_index
        offset = in_offset if kind == "input" else out_offset
        return int(offset[index[block_name]] + table[signal])

    def specs(entry: str | Sequence[str]) -> Sequence[str]:
        return [entry] if isinstance(entry, str) else entry

    # python-control's connect_map, input_map and output_map (the latter on the block outputs)
    connect_map = np.zeros((in_offset[-1], out_offset[-1]))
    for connection in connections:
        for source in connection[1:]:
            connect_map[locate(connection[0], "input"), locate(source, "output")] += 1.0
    input_map = np.zeros((in_offset[-1], len(inplist)))
    for column, entry in enumerate(inplist):
        for target in specs(entry):
            input_map[locate(target, "input"), column] = 1.0
    output_map = np.zeros((len(outlist), out_offset[-1]))
    for row, entry in enumerate(outlist):
        for source in specs(entry):
            output_map[row, locate(source, "output")] += 1.0

    n, m = int(state_offset[-1]), len(inplist)
    # column k: the k-th forward difference (states first, then inputs) at x0 = 0, u0 = 0
    x = np.zeros((n, n + m))
    x[:, :n] = eps * np.eye(n)
    u = np.zeros((m, n + m))
    u[:, n:] = eps * np.eye(m)
    matrices = [tuple(np.asarray(M, dtype=float) for M in (b.A, b.B, b.C, b.D)) for b in blocks]
    states = [x[state_offset[k]:state_offset[k + 1]] for k in range(len(blocks))]
    external = input_map @ u
    block_inputs = external
    for _ in range(len(blocks) + 1):         # python-control's bound on the fixed-point loop
        block_outputs = np.concatenate([
            C @ states[k] + D @ block_inputs[in_offset[k]:in_offset[k + 1]]
            for k, (_, _, C, D) in enumerate(matrices)])
        updated = connect_map @ block_outputs + external
        if np.array_equal(updated, block_inputs):
            break
        block_inputs = updated
    else:
        raise RuntimeError("algebraic loop detected")
    derivative = np.concatenate([
        A @ states[k] + B @ block_inputs[in_offset[k]:in_offset[k + 1]]
        for k, (A, B, _, _) in enumerate(matrices) if blocks[k].nstates])
    output = output_map @ block_outputs
    labels = [f"{block.name}_{state}" for block in blocks for state in block.state_labels]
    return control.ss(derivative[:, :n] / eps, derivative[:, n:] / eps, output[:, :n] / eps, output[:, n:] / eps,
                      inputs=list(inputs), outputs=list(outputs), states=labels, name=name)


def build_generalized_plant(spec: DesignSpec, *, prescale: bool = True) -> GeneralizedPlant:
    """Weighted generalized plant of a design spec (see the module docstring).

    P is assembled by :func:`interconnect_lti` (the numbers of
    :func:`control.interconnect`, computed at once) from the design model
    ``plant.linear_model(c_nom)`` and one SISO state-space block per weight.
    Each weight is a minimal realization (the constructors in
    :mod:`synthesis.weights` return coprime transfer functions), and every
    weight state is driven by its own input or observed through its own
    output, so the interconnection is minimal apart from plant modes hidden
    by the chosen channels; no further reduction is applied because it would
    rename and mix states. The states are then scaled by a diagonal
    similarity (``scipy.linalg.matrix_balance`` of ``[[A, B], [C, 0]]`` in
    the states only, like MATLAB's ``prescale``) so that metres, newtons and
    filter states of very different sizes do not spoil the LMI's conditioning;
    the transfer function is unchanged.

    Parameters
    ----------
    spec : DesignSpec
        A validated design.
    prescale : bool
        Apply the diagonal state scaling (default). ``False`` keeps the
        states in their physical units (plant states in m and m/s).

    Returns
    -------
    GeneralizedPlant

    Raises
    ------
    DesignFileError
        If the plant parameters or signal names are invalid.
    """
    resolved = _resolve(spec)
    plant = resolved.plant
    design_model = plant.linear_model(resolved.c_nom)
    plant_block = control.ss(design_model.A, design_model.B, design_model.C, design_model.D,
                             inputs=list(design_model.input_labels), outputs=list(design_model.output_labels),
                             states=list(design_model.state_labels), name="plant")
    forces = list(plant.force_inputs)
    blocks = [plant_block]
    connections: list[list[str]] = []
    inplist: list[str | list[str]] = []
    outlist: list[str | list[str]] = []
    input_names: list[str] = []
    output_names: list[str] = []

    disturbance_targets: dict[str, list[str]] = {}
    for index, channel in enumerate(resolved.disturbances):
        block = f"W_{channel.name}"
        blocks.append(_named(channel.weight, block))
        disturbance_targets.setdefault(channel.signal, []).append(f"{block}.out")
        inplist.append(f"{block}.in")
        input_names.append(channel.name)
    for signal, sources in disturbance_targets.items():
        connections.append([f"plant.{signal}", *sources])
    for index, channel in enumerate(resolved.measurements):
        block = f"W_n_{channel.signal}"
        blocks.append(_named(channel.weight, block))
        inplist.append(f"{block}.in")
        input_names.append(f"n_{channel.signal}")
    # Controls drive the plant's force inputs and the weights that penalize them.
    control_targets = {force: [f"plant.{force}"] for force in forces}
    for index, channel in enumerate(resolved.performance):
        block = f"W_{channel.name}"
        blocks.append(_named(channel.weight, block))
        if channel.signal in control_targets:
            control_targets[channel.signal].append(f"{block}.in")
        else:
            connections.append([f"{block}.in", f"plant.{channel.signal}"])
        outlist.append(f"{block}.out")
        output_names.append(channel.name)
    for force in forces:
        inplist.append(control_targets[force])
        input_names.append(force)
    for index, channel in enumerate(resolved.measurements):
        outlist.append([f"plant.{channel.signal}", f"W_n_{channel.signal}.out"])
        output_names.append(channel.signal)

    P = interconnect_lti(blocks, connections=connections, inplist=inplist, outlist=outlist,
                         inputs=input_names, outputs=output_names, name="P")
    if prescale:
        P = _prescale(P)
    return GeneralizedPlant(
        P=P, nmeas=len(resolved.measurements), ncon=len(forces), design_model=design_model, plant=plant,
        measurements=tuple(channel.signal for channel in resolved.measurements), controls=tuple(forces),
        c_nom=resolved.c_nom, disturbances=tuple(input_names[:-len(forces)]), performance=tuple(output_names[
            :len(resolved.performance)]), performance_norms=tuple(c.norms for c in resolved.performance))


def _prescale(system: control.StateSpace) -> control.StateSpace:
    """Diagonal state scaling balancing ``[[A, B], [C, 0]]`` (transfer function unchanged)."""
    from scipy.linalg import matrix_balance

    n = system.nstates
    if n == 0:
        return system
    A, B, C, D = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    size = n + max(B.shape[1], C.shape[0])
    M = np.zeros((size, size))
    M[:n, :n] = np.abs(A)
    M[:n, n:n + B.shape[1]] = np.abs(B)
    M[n:n + C.shape[0], :n] = np.abs(C)
    _, (scale, _) = matrix_balance(M, permute=False, separate=True)
    t = scale[:n]
    # Similarity x = T x~ with T = diag(t): A~ = T^-1 A T, B~ = T^-1 B, C~ = C T.
    return control.ss(A * t[None, :] / t[:, None], B / t[:, None], C * t[None, :], D,
                      inputs=list(system.input_labels), outputs=list(system.output_labels),
                      states=list(system.state_labels), name=system.name)


# ----------------------------------------------------------------------------- synthesis
@dataclass(frozen=True)
class Design:
    """A synthesized H-infinity design.

    Attributes
    ----------
    spec : DesignSpec
        The validated weights file.
    generalized_plant : GeneralizedPlant
        P and its bookkeeping.
    result : HinfResult
        What :func:`synthesis.hinfsyn` returned (controller ``K``, ``gamma``,
        ``gamma_opt``, ``certified_norm``, ``status``, ...).
    weights_text : str
        The weights file's text (for a spec given as an object, its canonical
        YAML dump).
    weights_sha256 : str
        SHA-256 (hex) of ``weights_text`` encoded as UTF-8 (for a file: of its
        exact bytes); controllers are cached by it. It covers the file only:
        keyword options given to :func:`synthesize` are not in it (they are
        in ``options``), so a cache should key on both when they are used.
    options : dict
        The solver options used (the file's ``solver`` section updated
        with the keyword arguments of :func:`synthesize`).
    elapsed : float
        Wall time of reading, building P, solving and certifying [s].
    details : object or None
        The structure's own outcome: a :class:`synthesis.symmetry.MirrorDesign`
        (both halves) for ``structure: mirror``, else ``None``.
    """

    spec: DesignSpec
    generalized_plant: GeneralizedPlant
    result: Any
    weights_text: str
    weights_sha256: str
    options: dict
    elapsed: float
    details: Any = None

    @property
    def controller(self) -> control.StateSpace:
        """K: inputs :attr:`measurements`, outputs :attr:`controls`."""
        return self.result.K

    @property
    def K(self) -> control.StateSpace:
        """Alias of :attr:`controller` (the name ``HinfResult`` uses)."""
        return self.result.K

    @property
    def gamma(self) -> float:
        """The level K is certified to (``result.gamma``)."""
        return self.result.gamma

    @property
    def certified_norm(self) -> float:
        """Closed-loop H-infinity norm computed independently of the LMI (``result.certified_norm``)."""
        return self.result.certified_norm

    @property
    def plant_name(self) -> str:
        return self.generalized_plant.plant.name

    @property
    def measurements(self) -> tuple[str, ...]:
        return self.generalized_plant.measurements

    @property
    def controls(self) -> tuple[str, ...]:
        return self.generalized_plant.controls

    @property
    def c_nom(self) -> float | np.ndarray:
        return self.generalized_plant.c_nom


def canonical_text(spec: DesignSpec) -> str:
    """Canonical YAML of a spec (sorted keys), used to hash specs not read from a file."""
    return yaml.safe_dump(spec.model_dump(mode="json"), sort_keys=True)


def synthesize(spec_or_path: DesignSpec | str | Path, **hinfsyn_options: Any) -> Design:
    """Build the generalized plant of a design and solve the H-infinity problem.

    Parameters
    ----------
    spec_or_path : DesignSpec, str or Path
        A validated spec or the path of a YAML weights file.
    **hinfsyn_options
        Keyword arguments of :func:`synthesis.hinfsyn` (or, for ``structure:
        mirror``, of :func:`synthesis.symmetry.hinfsyn_mirror`); they update
        the file's ``solver`` section.

    Returns
    -------
    Design
        With the controller named after the measurements and controls.

    Raises
    ------
    DesignFileError
        For an invalid weights file (naming the field), including a bad
        value of a ``solver`` option.
    ValueError
        For an unknown keyword option.
    synthesis.SynthesisError
        When the solve or the certificate fails (infeasible, numerical
        trouble, time limit, not certified), saying what was tried.
    """
    import time

    start = time.perf_counter()
    if isinstance(spec_or_path, DesignSpec):
        spec, text = spec_or_path, canonical_text(spec_or_path)
    else:
        text = _read_text(spec_or_path)
        spec = _parse(text, str(spec_or_path))
    try:
        _check_options(hinfsyn_options, "", _structure(spec))
    except DesignFileError as error:
        raise ValueError(f"synthesize() got an unknown option {error.field!r}: {error.message}") from None
    generalized = build_generalized_plant(spec)
    options = {**spec.solver, **hinfsyn_options}
    solve = _solver_function(_structure(spec))
    extra = {"plant": generalized.plant} if spec.structure == "mirror" else {}
    if spec.objective is not None:
        try:
            extra = {"channels": mixed_channels(spec, generalized)}
        except DesignFileError as error:
            source = "" if isinstance(spec_or_path, DesignSpec) else str(spec_or_path)
            raise DesignFileError(error.field, error.message, source) from None
    from synthesis.checks import DESIGN_LABEL

    label = DESIGN_LABEL.set(f"design {spec.name!r}"
                             + ("" if isinstance(spec_or_path, DesignSpec) else f" ({spec_or_path})"))
    try:
        result = solve(generalized.P, generalized.nmeas, generalized.ncon, **options, **extra)
    except ValueError as error:
        # A bad value of an option that came from the file's solver section: point at it.
        key = next((key for key in spec.solver if key not in hinfsyn_options and str(error).startswith(key)), None)
        if key is None:
            raise
        source = "" if isinstance(spec_or_path, DesignSpec) else str(spec_or_path)
        raise DesignFileError(f"solver.{key}", str(error), source) from None
    finally:
        DESIGN_LABEL.reset(label)
    details = None
    if spec.structure == "mirror":
        details, result = result, result.result  # MirrorDesign -> its HinfResult (certified on the full P)
    result = _name_controller(result, generalized)
    elapsed = time.perf_counter() - start
    return Design(spec=spec, generalized_plant=generalized, result=result, weights_text=text,
                  weights_sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(), options=options,
                  elapsed=elapsed, details=details)


def mixed_channels(spec: DesignSpec, generalized: GeneralizedPlant) -> list[dict]:
    """The `synthesis.h2hinfsyn` channels of a file with an ``objective``: one per norm
    tag, named after it, z = the outputs carrying the tag, w = ``objective.inputs`` or all."""
    objective = spec.objective
    disturbances = list(generalized.disturbances)
    channels = []
    for tag in ("hinf", "h2", "peak"):
        outputs = [name for name, norms in zip(generalized.performance, generalized.performance_norms)
                   if tag in norms]
        if not outputs:
            continue
        inputs = None
        if tag in objective.inputs:
            inputs = []
            for k, name in enumerate(objective.inputs[tag]):
                label = name if name.startswith("n_") else f"w_{name}"
                if label not in disturbances:
                    raise DesignFileError(f"objective.inputs.{tag}[{k}]",
                                          f"unknown disturbance {name!r}; expected one of "
                                          f"{', '.join(d.removeprefix('w_') for d in disturbances)}")
                inputs.append(label)
        channels.append({"name": tag, "norm": tag, "outputs": outputs, "inputs": inputs,
                         "weight": float(objective.minimize.get(tag, 0.0)),
                         "bound": objective.bounds.get(tag)})
    return channels


def _name_controller(result: Any, generalized: GeneralizedPlant) -> Any:
    """Give K the measurement and control names (K's signal order is P's)."""
    K = getattr(result, "K", None)
    if K is None:
        return result
    named = control.ss(K.A, K.B, K.C, K.D, inputs=list(generalized.measurements),
                       outputs=list(generalized.controls), name="K")
    try:
        return dataclasses.replace(result, K=named)
    except (TypeError, ValueError):
        return result
