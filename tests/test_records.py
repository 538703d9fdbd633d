"""The resumable JSON-lines log (gpat_env/data/records.py): kept, cut short, broken."""

import pytest

from gpat_env.data.records import keep_records, read_records


def test_a_log_reads_back_its_records_and_drops_a_last_line_cut_short(tmp_path, capsys):
    log = tmp_path / "log.jsonl"
    assert read_records(log) == ([], "")
    log.write_text('{"a": 1}\n{"a": 2}')  # no final newline: added to what is kept
    assert read_records(log) == ([{"a": 1}, {"a": 2}], '{"a": 1}\n{"a": 2}\n')
    log.write_text('{"a": 1}\n{"a": 2')
    records, kept = read_records(log)
    assert records == [{"a": 1}] and kept == '{"a": 1}\n'
    assert "log.jsonl line 2 is a record cut short" in capsys.readouterr().err
    keep_records(log, kept)
    assert log.read_text() == kept


@pytest.mark.parametrize(("text", "message"), [
    ('{"a": 1\n{"a": 2}\n', r"log\.jsonl line 1 is not a JSON record"),
    ('[1, 2]\n{"a": 2}\n', r"log\.jsonl line 1 is list, not a record"),
])  # fmt: skip
def test_a_broken_line_before_the_last_names_the_file_and_line(tmp_path, text, message):
    log = tmp_path / "log.jsonl"
    log.write_text(text)
    with pytest.raises(ValueError, match=message):
        read_records(log)
