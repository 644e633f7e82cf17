"""Record layouts of a law: its parameter and state fields after the shared header."""

from __future__ import annotations

import numpy as np

from forceimpedance.kernels.controller import PARAMS_HEADER, STATE_HEADER


def layout(law: str, params: tuple[str, ...], state: tuple[str, ...]) -> tuple[np.dtype, np.dtype]:
    """The parameter and state record dtypes of the law ``law``.

    Every field is a float64; the parameter record starts with the header
    ``max_age, Mx, Bx`` and the state record with ``age``
    (:mod:`forceimpedance.kernels.controller`); the dtypes carry the law's name in their
    metadata, so that a record array tells which law it belongs to
    (:func:`forceimpedance.laws.law_of`).

    Parameters
    ----------
    law : str
        The law's registered name.
    params, state : tuple of str
        The law's own fields, after the header (a header name among them is refused).

    Returns
    -------
    (np.dtype, np.dtype)
        ``PARAMS`` and ``STATE``.

    Raises
    ------
    ValueError
        If a field name repeats or repeats a header field.
    """
    for what, header, names in (("params", PARAMS_HEADER, params), ("state", STATE_HEADER, state)):
        every = header + tuple(names)
        if len(set(every)) != len(every):
            raise ValueError(f"{law}: {what} fields must be unique and not repeat the header "
                             f"{header}, got {tuple(names)}")  # fmt: skip
    meta = {"law": law}
    p = np.dtype([(n, "f8") for n in PARAMS_HEADER + tuple(params)], metadata=meta)
    s = np.dtype([(n, "f8") for n in STATE_HEADER + tuple(state)], metadata=meta)
    return p, s


def index_of(dtype: np.dtype, names: str) -> tuple[int, ...]:
    """Column indices of the space-separated field ``names`` in a record ``dtype`` (a
    compiled law reads its row ``p[MX]`` with the constants so obtained).

    Parameters
    ----------
    dtype : np.dtype
        A law's ``PARAMS`` or ``STATE``.
    names : str
        Field names, separated by spaces.

    Returns
    -------
    tuple of int
    """
    return tuple(dtype.names.index(n) for n in names.split())
