"""run_datagen's hand-over to the stage runner: the Dask scheduler and the progress callback
as given, and the summary's wall time within the call's own."""

from antplan.experiments import datagen as dg
from markers import HAS_NATIVE

FAST = "native" if HAS_NATIVE else "python"


def test_the_run_hands_its_scheduler_and_progress_to_the_stage_and_times_itself(
    monkeypatch, tmp_path
):
    """``scheduler`` and ``progress`` reach the stage runner as given, and the summary's wall
    time lies within the call's own."""
    import time

    seen, real = [], dg.run_stage

    def stage(name, fn, jobs, workers, scheduler, progress, timeout):
        seen.append((name, scheduler, progress, timeout))
        return real(name, fn, jobs, workers, None, progress, timeout)  # the work, done locally

    monkeypatch.setattr(dg, "run_stage", stage)
    heard = []
    t0 = time.perf_counter()
    summary = dg.run_datagen(
        dg.DatagenConfig(range(0, 1), 2, FAST),
        tmp_path / "train",
        workers=1,
        scheduler="tcp://127.0.0.1:1",
        progress=lambda *event: heard.append(event),
        scheduler_timeout=7.0,
    )
    elapsed = time.perf_counter() - t0
    assert [s[:2] for s in seen] == [("datagen", "tcp://127.0.0.1:1")]
    assert seen[0][2] is not None and seen[0][3] == 7.0 and heard
    assert 0 < summary.wall <= elapsed
