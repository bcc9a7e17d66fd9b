"""The flagship scene from Python: fold, surgery, token round the tube."""

import pytest
import topocoll as tc


def test_the_sheet_closes_into_a_tube_and_the_token_goes_round():
    scene = tc.TubeScene(20, 2)
    phases = []
    s = scene.run(lambda phase, step, time: phases.append(phase), every=500)
    assert s["merged_pairs"] == 2
    assert s["counts_before"] == (126, 267, 182, 40)
    assert s["counts_after"] == (120, 260, 180, 40)
    assert s["betti_after"] == (1, 1, 0, 0)
    assert s["valid_after"]
    assert scene.complex.counts == (120, 260, 180, 40)
    assert scene.complex.is_valid()
    assert s["token_laps"] == 1 and s["seam_crossings"] == 1 and s["token_turns"] == 0
    assert len(s["merges"]) == 1 and s["merges"][0]["pairs"] == 2 and s["merges"][0]["gap"] < 0.05
    assert s["max_energy_rise_after"] <= 1e-12 * s["merges"][0]["before"]["energy"]
    assert "closed" in phases and phases[0] == "folding" and phases[-1] == "token"
    assert "Betti (1,1,0,0)" in s["text"]


def test_the_2d_ring():
    s = tc.TubeScene(12, dimension=2, laps=2).run()
    assert s["counts_after"] == (24, 36, 12)
    assert s["betti_after"] == (1, 1, 0)
    assert s["token_laps"] == 2


def test_an_exception_in_a_frame_stops_the_run():
    class Stop(Exception):
        pass

    def frame(phase, step, time):
        if step >= 1000:
            raise Stop()

    scene = tc.TubeScene(20, 2)
    with pytest.raises(Stop):
        scene.run(frame, every=100)
    assert scene.mechanics.steps == 1000
    assert scene.complex.counts == (126, 267, 182, 40)


def test_bad_options():
    with pytest.raises(ValueError, match="check_every"):
        tc.TubeScene(check_every=0)
    with pytest.raises(ValueError, match="nx"):
        tc.TubeScene(2, 2)
