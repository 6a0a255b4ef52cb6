"""User-facing errors: one line that says what is wrong and where (file, row, column)."""

from __future__ import annotations


class FlightDataError(ValueError):
    """Bad input data. ``str(error)`` is a single line meant for the user, without traceback."""

    def __init__(self, path: object, problem: str, *, row: int | None = None,
                 column: str | None = None) -> None:
        where = str(path)
        if row is not None:
            where += f", row {row}"
        if column is not None:
            where += f", column '{column}'"
        super().__init__(f"{where}: {problem}")
        self.path = path
        self.problem = problem
        self.row = row
        self.column = column

    def __reduce__(self) -> tuple[object, ...]:
        # pickled as it was made: a part of a file read on a Dask worker raises it there
        return (_flight_data_error, (self.path, self.problem, self.row, self.column))


def _flight_data_error(path: object, problem: str, row: int | None, column: str | None
                       ) -> FlightDataError:
    return FlightDataError(path, problem, row=row, column=column)


class ParameterError(ValueError):
    """A bad command-line or GUI parameter (unknown aircraft type, bad --segment, ...)."""


def count_dropped(dropped: dict[str, int], why: str, n: int) -> None:
    """Add ``n`` rows (or frames, or reports) left out for the reason ``why``; 0 adds nothing.

    Every loader and filter counts what it leaves out through this, so that the counts a user
    sees are by reason, summed over every step that dropped something.
    """
    if n:
        dropped[why] = dropped.get(why, 0) + int(n)
