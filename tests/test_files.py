"""Every output is written atomically: on a failure the old file stays, byte for byte."""

import subprocess
import sys
import textwrap

import pytest

from gbump.model.errors import GbumpError
from gbump.model.files import output_file, output_folder, write_text

# A child process whose file-size limit is LIMIT bytes writes one output over an old one.
_CHILD = textwrap.dedent("""
    import resource, sys
    resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[1]), resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
    from gbump.__main__ import main
    sys.exit(main(sys.argv[2:]))
""")


def _limited(limit, *argv):
    return subprocess.run([sys.executable, "-c", _CHILD, str(limit), *argv], capture_output=True, text=True)


@pytest.mark.parametrize("argv, name", [
    (["render", "torus-spheres", "--size", "64x48"], "old.png"),
    (["render", "torus-spheres", "--size", "64x48"], "old.exr"),
    (["config", "--write"], "old.toml"),
], ids=["png", "exr", "toml"])
def test_a_file_size_limit_leaves_the_old_file(tmp_path, argv, name):
    old = tmp_path / name
    old.write_bytes(b"the previous output, which must survive\n")
    flag = [] if argv[0] == "config" else ["-o"]
    done = _limited(200, *argv, *flag, str(old))
    assert done.returncode != 0
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and str(old) in lines[0] and "file-size limit" in lines[0], done.stderr
    assert old.read_bytes() == b"the previous output, which must survive\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # no temporary file left behind


def test_the_writer_creates_missing_folders_and_keeps_the_mode(tmp_path):
    path = write_text(tmp_path / "a" / "b" / "c.txt", "text\n")
    assert path.read_text() == "text\n"
    assert path.stat().st_mode & 0o777 == 0o644 or path.stat().st_mode & 0o044


def test_folders_and_files_given_for_each_other_are_named(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(GbumpError, match="is a folder, not a file"):
        output_file(tmp_path)
    with pytest.raises(GbumpError, match=r"file: is a file, not a folder"):
        output_folder(tmp_path / "file")
    with pytest.raises(GbumpError, match=r"x\.png: .*file is a file, not a folder"):
        output_file(tmp_path / "file" / "x.png")
