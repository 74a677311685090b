"""Issue 16 item 5: configuration is read in one module (``facecast.config``): the environment
variables, the folders and the configuration file. A scan of the package finds no other module
reading a FACECAST_ or XDG_ variable."""

import re

import pytest

from facecast import config
from facecast.errors import DataFileError
from tests.conftest import ROOT


def test_only_the_config_module_reads_facecast_and_xdg_variables():
    pattern = re.compile(r"""environ(?:\.get)?\s*[\[(]\s*["'](FACECAST_|XDG_)""")
    found = [
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / "src" / "facecast").rglob("*.py")
        if p.name != "config.py" and pattern.search(p.read_text(encoding="utf-8"))
    ]
    assert found == []
    # and the module names every variable the docs' configuration table lists, no more
    text = (ROOT / "docs" / "README.md").read_text(encoding="utf-8")
    documented = set(re.findall(r"^\| `(FACECAST_\w+)` \|", text, re.M))
    assert set(config.ENV) == documented and "FACECAST_LOG" in documented
    # every variable the package mentions is one of them
    mentioned = {
        m
        for p in (ROOT / "src" / "facecast").rglob("*.py")
        for m in re.findall(r'"(FACECAST_[A-Z_]+)"', p.read_text(encoding="utf-8"))
    }
    assert mentioned <= set(config.ENV)


def test_folders_follow_xdg_and_the_file_is_checked(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "c"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "d"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "k"))
    monkeypatch.delenv("FACECAST_GESTICON", raising=False)
    assert config.config_path() == tmp_path / "c" / "facecast" / "config.toml"
    assert config.data_dir() == tmp_path / "d" / "facecast"
    assert config.cache_dir() == tmp_path / "k" / "facecast"
    assert config.settings() == {}
    from facecast.gesticon.library import GesticonError, default_db_path

    assert default_db_path() == tmp_path / "d" / "facecast" / "gesticon.sqlite"
    config.config_path().parent.mkdir(parents=True)
    config.config_path().write_text('[gesticon]\ndb = "~/clips.sqlite"\n')
    assert default_db_path().name == "clips.sqlite" and "~" not in str(default_db_path())
    config.config_path().write_text("[gesticon\n")
    with pytest.raises(DataFileError, match="bad configuration") as e:
        config.settings()
    assert e.value.file == str(config.config_path())
    with pytest.raises(GesticonError, match="bad configuration"):
        default_db_path()
    monkeypatch.setenv("FACECAST_GESTICON", str(tmp_path / "env.sqlite"))
    assert default_db_path() == tmp_path / "env.sqlite"  # the variable wins over the file
    with pytest.raises(KeyError, match="not one of facecast's"):
        config.env("HOME")
