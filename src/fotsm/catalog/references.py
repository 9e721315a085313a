"""References by name or by plain mapping, for the joint-space controllers.

A reference is a `SignalVector`, the name of a built-in one (`REFERENCES`), or a mapping,
`{"kind": "sinusoids", "offset": .., "amplitude": .., "omega": .., "phase": ..}` or
`{"kind": "point-to-point", "start": .., "end": .., "t0": .., "duration": ..}` (numbers or one
per joint).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from fotsm.errors import ConfigurationError
from fotsm.signals import SignalVector, feng_reference

REFERENCES: dict[str, Callable[[], SignalVector]] = {"feng-2002": feng_reference}
REFERENCE_KINDS: dict[str, Callable[..., SignalVector]] = {
    "sinusoids": SignalVector.sinusoids,
    "point-to-point": SignalVector.point_to_point,
}


def reference_from_spec(spec: object, n_joints: int) -> SignalVector:
    """A reference of `n_joints` components from a `SignalVector`, a built-in name or a mapping."""
    if isinstance(spec, str):
        if spec not in REFERENCES:
            raise ConfigurationError(f"reference must be one of {', '.join(sorted(REFERENCES))} or a mapping; got {spec!r}")
        reference = REFERENCES[spec]()
    elif isinstance(spec, Mapping):
        fields = dict(spec)
        kind = fields.pop("kind", None)
        if kind not in REFERENCE_KINDS:
            raise ConfigurationError(f"reference kind must be one of {', '.join(sorted(REFERENCE_KINDS))}; got {kind!r}")
        try:
            reference = REFERENCE_KINDS[kind](**fields)
        except TypeError as error:
            raise ConfigurationError(f"reference of kind {kind!r}: {error}") from None
    elif isinstance(spec, SignalVector):
        reference = spec
    else:
        raise ConfigurationError(f"reference must be a SignalVector, a built-in name or a mapping; got {spec!r}")
    if reference.size == 1 and n_joints > 1:
        reference = SignalVector(list(reference.components) * n_joints)
    if reference.size != n_joints:
        raise ConfigurationError(f"the reference has {reference.size} components but the plant has {n_joints} joints")
    return reference
