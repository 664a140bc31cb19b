"""The general loop's log as C doubles: :class:`RowLog` (each row packed as it is made) and :func:`stack_flat`.

:func:`mecanum.sim.stepper.advance` gives its rows' values row after row, either into a flat list
(``Simulation.step``'s row) or, for ``Simulation.run``, into a :class:`RowLog`: one ``struct`` call per row
into the log's buffer while the row's values are fresh in the cache. Packing a whole run's flat list at the
end read every value back from memory and cost about twice as much a value, 12-19 ns
(docs/decisions.md#general-step-loop). Either way the (N, width) array is the same doubles.
"""

from __future__ import annotations

import struct

import numpy as np

__all__ = ["RowLog", "stack_flat"]


def stack_flat(flat: list, n: int, width: int) -> np.ndarray:
    """The (n, width) array of n log rows given row after row in ``flat`` (:func:`mecanum.sim.stepper.advance`'s
    list); a ValueError when a part's log values are not one per name of its ``log_columns``."""
    if len(flat) != n * width:
        raise ValueError(f"simulation: the log has {len(flat)} values for {n} steps of {width} columns: the "
                         "controller's and the plant's log_values() must give one value per name of their log_columns")
    buf = bytearray(8 * n * width)  # packed as C doubles by struct: twice as fast as np.fromiter, the same doubles
    try:
        struct.pack_into(f"{n * width}d", buf, 0, *flat)
    except struct.error:  # a value struct does not take as a double (None, a numeric str): numpy's conversion
        return np.array(flat, dtype=float).reshape(n, width)
    return np.frombuffer(buf).reshape(n, width)


class RowLog:
    """The log of ``n`` rows of ``width`` values, packed row by row: :func:`~mecanum.sim.stepper.advance` calls
    ``pack(buf, offset, *row)`` and moves ``offset`` (bytes) on by ``size``. A row struct refuses (a value that
    is no number, such as None, or a row of another width: a user's component) ends the packing: :meth:`spill`
    turns the log into :func:`stack_flat`'s flat list (the rows before as the doubles they were packed to,
    which are what numpy makes of those values too), and :meth:`array` is then ``stack_flat`` of it: the
    same array, or the same error, as packing the flat list at the end."""

    def __init__(self, n: int, width: int):
        self.n, self.width = n, width
        self.buf = bytearray(8 * n * width)
        self.size = 8 * width
        self.pack = struct.Struct(f"{width}d").pack_into  # None once spilled
        self.offset = 0  # bytes packed so far
        self.flat: list | None = None  # the values, once spilled

    def spill(self, offset: int) -> list:
        """Stop packing at ``offset`` (bytes, the rows packed so far): the flat list of the values, those rows'
        first, for the caller to extend."""
        self.pack = None
        self.flat = list(struct.unpack_from(f"{offset // 8}d", self.buf))
        return self.flat

    def array(self) -> np.ndarray:
        """The (n, width) log (every row given: packed, or spilled and then given to :attr:`flat`)."""
        if self.flat is not None:
            return stack_flat(self.flat, self.n, self.width)
        if self.offset != len(self.buf):  # (fewer rows than n: not a whole run)
            return stack_flat(list(struct.unpack_from(f"{self.offset // 8}d", self.buf)), self.n, self.width)
        return np.frombuffer(self.buf).reshape(self.n, self.width)
