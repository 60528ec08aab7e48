"""Training schedules: each one's defaults, the one-cycle learning rate, and choosing
participants for an experiment."""

import pytest
import torch

from simgesture.recognition.training.fit import TrainSettings, _scheduler
from simgesture.streams.types import Dataset
from simgesture.study.population import training_participants


def test_the_paper_schedule_is_the_studys_and_fast_is_the_default():
    paper = TrainSettings.for_schedule("paper")
    assert (paper.learning_rate, paper.batch_size, paper.max_epochs, paper.patience) == (
        1e-4,
        32,
        150,
        20,
    )
    assert TrainSettings().schedule == "fast"
    fast = TrainSettings.for_schedule("fast", max_epochs=6, patience=None)
    assert (fast.max_epochs, fast.patience, fast.batch_size) == (6, 10, 128)


def test_unknown_schedules_and_bad_settings_are_errors_that_name_them():
    with pytest.raises(ValueError, match="schedule"):
        TrainSettings.for_schedule("slow")
    with pytest.raises(ValueError, match="learning_rate"):
        TrainSettings(learning_rate=0.0)
    with pytest.raises(ValueError, match="max_epochs"):
        TrainSettings(max_epochs=0)


def _learning_rates(settings: TrainSettings, steps_per_epoch: int) -> list[float]:
    optimiser = torch.optim.Adam([torch.nn.Parameter(torch.zeros(1))], lr=settings.learning_rate)
    scheduler = _scheduler(optimiser, settings, steps_per_epoch)
    rates = []
    for _ in range(settings.max_epochs * steps_per_epoch):
        rates.append(optimiser.param_groups[0]["lr"])
        optimiser.step()
        if scheduler is not None:
            scheduler.step()
    return rates


def test_fast_warms_up_to_its_peak_then_anneals_and_paper_stays_constant():
    rates = _learning_rates(TrainSettings(max_epochs=10, learning_rate=3e-3), 20)
    peak = max(range(len(rates)), key=rates.__getitem__)
    assert rates[peak] == pytest.approx(3e-3, rel=1e-3)
    assert 0.1 * len(rates) < peak < 0.2 * len(rates)  # 15 % warm-up
    assert rates[0] < 3e-3 / 10 and rates[-1] < 3e-3 / 100
    assert set(_learning_rates(TrainSettings.for_schedule("paper", max_epochs=3), 5)) == {1e-4}


class _Session:
    def __init__(self, participant: str) -> None:
        self.participant = participant


def test_the_curve_trains_on_the_first_participants_after_the_validation_one():
    dataset = Dataset(
        manifest=None,
        sessions=tuple(  # type: ignore[arg-type]
            _Session(f"P{i:02d}") for i in range(1, 11) for _ in range(2)
        ),
    )
    chosen = training_participants(dataset, ["P09", "P10"], 3)
    assert chosen == ["P01", "P02", "P03", "P04", "P09", "P10"]
    with pytest.raises(ValueError, match="7 besides"):
        training_participants(dataset, ["P09", "P10"], 8)


def test_an_explicit_fold_validates_on_the_first_other_participants():
    from simgesture.recognition.data.splits import explicit_fold

    keys = [f"P{i:02d}/S{s}" for i in range(1, 7) for s in (1, 2)]
    (fold,) = explicit_fold(keys, ["P06"], validation_participants=2)
    assert fold.validation == ("P01/S1", "P01/S2", "P02/S1", "P02/S2")
    assert set(fold.train) == {f"P0{i}/S{s}" for i in (3, 4, 5) for s in (1, 2)}
    with pytest.raises(ValueError, match="at least 6 participants"):
        explicit_fold(keys, ["P06"], validation_participants=5)
