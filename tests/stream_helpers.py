"""A run's rows handed out chunk by chunk, as the job layer's streams hand them out."""

from __future__ import annotations

from nurbscli.plan import Setpoints, take_rows


class Stream:
    """Setpoints handed out in chunks at the given row boundaries (``chunks()``
    and ``count``, as a :class:`~nurbscli.job.path_stream.SetpointStream`), as
    often as asked."""

    def __init__(self, sp: Setpoints, cuts) -> None:
        self.setpoints, self.count = sp, sp.count
        self.bounds = list(zip([0, *cuts], [*cuts, sp.count], strict=True))

    def chunks(self):
        for lo, hi in self.bounds:
            yield take_rows(self.setpoints, lo, hi)
