"""The flagship scene from Python: fold, surgery, token round the tube."""

import io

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
    assert s["tube"] and s["problem"] == "" and scene.gap == 0.0
    assert 1 <= s["surgery_checks"] < s["reach_checks"] // 100


def test_the_tube_scene_shows_its_phase_gap_and_speed(capsys):
    pytest.importorskip("tqdm")
    s = tc.TubeScene(20, 2, settle_steps=10).run(every=2000, progress=True)
    err = capsys.readouterr().err
    assert s["tube"]
    assert "folding" in err and "gap" in err and "step/s" in err and "token" in err


def test_a_run_that_is_not_a_tube_says_so():
    scene = tc.TubeScene(20, 2, max_fold_steps=500)
    with pytest.warns(RuntimeWarning, match="not a tube: the sheet did not close within 500 steps"):
        s = scene.run()
    assert not s["tube"] and "did not close" in s["problem"] and s["token_steps"] == 0
    assert "NOT A TUBE" in s["text"]
    assert scene.gap > 1.0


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


def _row_counts(F):
    return (2 * F + 2, 3 * F + 1, F)


def test_a_tissue_grows_and_divides_staying_a_row_of_quads():
    g = tc.GrowthScene(3, growth_rate=0.2, divide_every=20, threads=1)
    assert g.complex.counts == _row_counts(3)
    batches = 0
    while g.cells < 40:
        if g.step() == 0:
            continue
        batches += 1
        F = g.cells
        assert g.complex.counts == _row_counts(F)
        assert g.complex.is_valid()
        assert g.complex.betti() == (1, 0, 0)
        assert g.stats["mass_before_division"] == pytest.approx(g.mass, rel=1e-14)
        # Vertex masses are the cells' shared among their corners.
        assert g.complex.field(0, "m").sum() == pytest.approx(g.mass, rel=1e-12)
    assert batches > 4
    assert g.stats["divisions"] == g.cells - 3


def test_growth_runs_with_a_progress_bar_and_writes_a_series(tmp_path):
    tqdm = pytest.importorskip("tqdm")
    g = tc.GrowthScene(2, growth_rate=0.2)
    with tqdm.tqdm(total=20, file=io.StringIO()) as bar:
        steps = g.run(20, progress=bar.update, series=tmp_path / "g.h5", frame_every=100)
    # The bar counts the cells gained: from 2 to where the run stopped.
    assert bar.n == g.cells - 2 and g.cells >= 20
    assert steps == g.mechanics.steps
    assert (tmp_path / "g.h5").exists() and (tmp_path / "g.xdmf").exists()


def test_growth_run_needs_a_limit_and_checks_its_options():
    with pytest.raises(ValueError, match="cells or max_steps"):
        tc.GrowthScene().run()
    with pytest.raises(ValueError, match="division_area"):
        tc.GrowthScene(division_area=0.5)
    with pytest.raises(ValueError, match="initial_cells"):
        tc.GrowthScene(0)


def test_a_growth_run_stopped_by_its_progress_keeps_the_frames_written(tmp_path):
    class Stop(Exception):
        pass

    def progress(gained):
        raise Stop()

    g = tc.GrowthScene(2, growth_rate=0.2)
    with pytest.raises(Stop):
        g.run(1000, progress=progress, series=tmp_path / "g.h5", frame_every=10)
    assert g.complex.is_valid()
    assert (tmp_path / "g.h5").exists() and (tmp_path / "g.xdmf").exists()
    assert "frame_1" in (tmp_path / "g.xdmf").read_text()
