"""itasc.Log: the columns of a run's log.csv as NumPy arrays."""

import numpy as np


class Log:
    """The log of a simulated run: one row per cycle, the columns of log.csv (include/itasc/io/run_log.hpp).

    ``log[name]`` is the column ``name`` (1-D, one value per cycle) when there is one, else the group
    of columns ``name_*`` (2-D, cycles x columns, in file order), e.g. ``log["t"]`` (s),
    ``log["q"]`` (rad or m, one column per joint), ``log["qdot"]``, ``log["y"]``, ``log["yd"]``,
    ``log["z"]`` (m), ``log["est"]``, ``log["sigma"]``, ``log["true"]`` (one column per uncertainty
    coordinate, m or rad), ``log["nees"]``, ``log["health"]`` (0 ok, 1 degraded, 2 failed), ``log["held"]`` (1: the robot
    holds), ``log["health_<feature>"]`` (the feature's state: 0 ok, 1 degraded, 2 dropped,
    3 re-acquiring, 4 held).
    ``log.names("q")`` gives the group's names after the prefix (the joint names). An empty field of
    log.csv (no value) is NaN. Whatever columns log.csv gains, they are here by their names.

    The arrays are read-only views of ``log.data``, which the Log owns: copy one to change it.
    ``log.summary`` is summary.json as a dict (None before the run is complete); ``log.directory``
    where log.csv and summary.json were written (None: Simulator(out=None) writes no files).
    """

    def __init__(self, columns, data, summary=None, directory=None):
        self.columns = list(columns)
        data = np.asarray(data, dtype=np.float64)
        if data.ndim != 2 or data.shape[1] != len(self.columns):
            raise ValueError(f"Log: expected data of shape (cycles, {len(self.columns)}), got {data.shape}")
        data.flags.writeable = False
        self.data = data
        self.summary = summary
        self.directory = directory
        self._index = {c: i for i, c in enumerate(self.columns)}

    def __len__(self):
        return self.data.shape[0]

    def _group(self, prefix):
        p = prefix + "_"
        return [i for i, c in enumerate(self.columns) if c.startswith(p)]

    def __contains__(self, key):
        return key in self._index or bool(self._group(key))

    def __getitem__(self, key):
        i = self._index.get(key)
        if i is not None:
            return self.data[:, i]
        cols = self._group(key)
        if not cols:
            raise KeyError(f"{key!r}: no column {key!r} and no columns {key}_*; groups: {', '.join(self.groups())}")
        if cols == list(range(cols[0], cols[-1] + 1)):
            return self.data[:, cols[0]:cols[-1] + 1]
        out = self.data[:, cols]
        out.flags.writeable = False
        return out

    def group(self, prefix):
        """The columns ``prefix_*`` (2-D, cycles x columns), even where a column ``prefix`` exists too."""
        cols = self._group(prefix)
        if not cols:
            raise KeyError(f"no columns {prefix}_*")
        out = self.data[:, cols]
        out.flags.writeable = False
        return out

    def names(self, prefix):
        """The names of the columns ``prefix_*`` without the prefix: ``log.names("q")`` gives the joint names."""
        n = len(prefix) + 1
        return [self.columns[i][n:] for i in self._group(prefix)]

    def groups(self):
        """Every key: the column names without a group, and the group prefixes (text before the first '_')."""
        seen = []
        for c in self.columns:
            k = c.split("_", 1)[0] if "_" in c else c
            if k not in seen:
                seen.append(k)
        return seen

    def __repr__(self):
        return f"<itasc.Log: {len(self)} cycles, {len(self.columns)} columns: {', '.join(self.groups())}>"
