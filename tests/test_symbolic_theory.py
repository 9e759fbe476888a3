"""docs/theory.md is rendered from the derivations; it must be what the code renders now."""

from pathlib import Path

from granular_graph.symbolic.theory import THEORY_PATH, main, render_theory

ROOT = Path(__file__).resolve().parents[1]


def test_theory_md_is_exactly_what_the_derivations_render():
    assert THEORY_PATH == ROOT / "docs" / "theory.md"
    # If this fails after a change to the derivations: python -m granular_graph.symbolic.theory
    assert THEORY_PATH.read_text(encoding="utf-8") == render_theory()


def test_theory_states_every_simplification_as_zero_and_corrects_the_seeds_slips():
    text = render_theory()
    assert "(not 0!)" not in text
    assert "which is inverted" in text
    assert "1.556816176" in text and "prints 1.57" in text and "2.881536428" in text
    assert "3N_0/5" in text


def test_check_mode_flags_an_out_of_date_file(tmp_path, capsys):
    stale = tmp_path / "theory.md"
    stale.write_text("old\n", encoding="utf-8")
    assert main(["--check", "--output", str(stale)]) == 1
    assert "out of date" in capsys.readouterr().err
    assert main(["--output", str(stale)]) == 0 and main(["--check", "--output", str(stale)]) == 0
