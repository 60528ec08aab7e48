"""Score terms that are not covered by whole missions."""

from simgesture.missions.scoring import EventCounter


def count(flags, merge_within=0):
    counter = EventCounter(merge_within)
    for flag in flags:
        counter.update(flag)
    return counter.count


def test_an_event_counts_once_however_long_it_lasts():
    assert count([0, 1, 1, 1, 0, 0, 1, 0]) == 2
    assert count([1, 1, 0]) == 1 and count([0, 0]) == 0


def test_contact_chatter_within_the_merge_window_is_one_collision():
    chatter = [1, 0, 1, 0, 0, 1]  # gaps of 1 and 2 steps
    assert count(chatter, merge_within=0) == 3
    assert count(chatter, merge_within=2) == 1
    assert count([1, 0, 0, 0, 1], merge_within=2) == 2  # a 3-step gap is a new collision
