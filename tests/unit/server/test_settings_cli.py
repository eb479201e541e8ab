"""Server settings validation and the serve / models command lines (no torch needed)."""

from __future__ import annotations

import argparse

import pytest

from optisight.cli import models as models_cli
from optisight.cli import serve as serve_cli
from optisight.errors import ConfigError
from optisight.server.settings import DEFAULT_DETECTOR, DEFAULT_SEGMENTER, ServerSettings


def _parse(*argv: str) -> ServerSettings:
    parser = argparse.ArgumentParser()
    serve_cli.register(parser.add_subparsers())
    return serve_cli.settings_from_args(parser.parse_args(["serve", *argv]))


def test_defaults_bind_loopback_with_the_paper_models() -> None:
    s = _parse()
    assert s.host == "127.0.0.1" and s.token is None
    assert (s.detector, s.segmenter, s.sam3) == (DEFAULT_DETECTOR, DEFAULT_SEGMENTER, None)
    assert s.max_request_bytes == 16 * 1024 * 1024


def test_none_disables_models_and_sam3_replaces_the_pair() -> None:
    s = _parse("--vlm", "none", "--segmenter", "none")
    assert s.vlm is None and s.segmenter is None and s.detector == DEFAULT_DETECTOR
    s3 = _parse("--sam3", "facebook/sam3")
    assert (s3.detector, s3.segmenter, s3.sam3) == (None, None, "facebook/sam3")
    with pytest.raises(ConfigError, match="either --sam3"):
        _parse("--sam3", "x", "--detector", "y")


def test_all_flags_reach_the_settings() -> None:
    s = _parse(
        "--vlm",
        "m",
        "--device",
        "cpu",
        "--dtype",
        "bfloat16",
        "--max-image-side",
        "320",
        "--port",
        "9001",
        "--token",
        "tok-9f3a",
        "--max-request-mb",
        "2",
        "--request-timeout-s",
        "5",
        "--max-concurrency",
        "3",
        "--trust-remote-code",
        "--threads",
        "1",
    )
    assert (s.vlm, s.device, s.dtype, s.max_image_side, s.port) == (
        "m",
        "cpu",
        "bfloat16",
        320,
        9001,
    )
    assert (s.token, s.max_request_mb, s.request_timeout_s, s.max_concurrency) == (
        "tok-9f3a",
        2.0,
        5.0,
        3,
    )
    assert s.trust_remote_code and s.threads == 1
    assert "tok-9f3a" not in repr(s)  # the token is kept out of repr


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"host": "0.0.0.0"}, "without --token"),
        ({"max_concurrency": 0}, "max_concurrency"),
        ({"request_timeout_s": 0}, "request_timeout_s"),
        ({"detector": None, "segmenter": "s"}, "needs a --detector"),
    ],
)
def test_invalid_settings(kwargs: dict, needle: str) -> None:
    with pytest.raises(ConfigError, match=needle):
        ServerSettings(**kwargs)


def test_public_bind_is_allowed_with_a_token() -> None:
    assert ServerSettings(host="0.0.0.0", token="x").host == "0.0.0.0"


def test_models_make_tiny_parser() -> None:
    parser = argparse.ArgumentParser()
    models_cli.register(parser.add_subparsers())
    args = parser.parse_args(["models", "make-tiny", "--out", "d", "--which", "sam", "sam3"])
    assert args.func is models_cli.make_tiny and args.which == ["sam", "sam3"]
    with pytest.raises(SystemExit):
        parser.parse_args(["models", "make-tiny", "--out", "d", "--which", "gpt"])


def test_an_empty_token_is_refused_from_every_source(tmp_path, monkeypatch) -> None:
    monkeypatch.delenv(serve_cli.TOKEN_ENV, raising=False)
    with pytest.raises(ConfigError, match="empty"):
        _parse("--token", "")  # --token "$UNSET_VARIABLE"
    blank = tmp_path / "blank"
    blank.write_text("\n")
    with pytest.raises(ConfigError, match="empty"):
        _parse("--token-file", str(blank))
    monkeypatch.setenv(serve_cli.TOKEN_ENV, "  ")
    with pytest.raises(ConfigError, match="empty"):
        _parse()
    with pytest.raises(ConfigError, match="empty"):
        ServerSettings(token="")


def test_token_from_file_or_environment_never_needs_the_command_line(tmp_path, monkeypatch):
    monkeypatch.delenv(serve_cli.TOKEN_ENV, raising=False)
    secret = tmp_path / "token"
    secret.write_text("s3cret-from-file\n")
    assert _parse("--token-file", str(secret)).token == "s3cret-from-file"
    monkeypatch.setenv(serve_cli.TOKEN_ENV, "s3cret-from-env")
    assert _parse().token == "s3cret-from-env"
    assert _parse("--token-file", str(secret)).token == "s3cret-from-file"  # file wins
    with pytest.raises(ConfigError, match="not both"):
        _parse("--token", "a", "--token-file", str(secret))
    with pytest.raises(ConfigError, match="cannot read"):
        _parse("--token-file", str(tmp_path / "missing"))


def test_binding_beyond_loopback_warns_loudly() -> None:
    from optisight.server.settings import exposure_warning

    assert exposure_warning(ServerSettings()) is None
    warning = exposure_warning(ServerSettings(host="0.0.0.0", token="t"))
    assert warning is not None and "cleartext" in warning and "0.0.0.0" in warning
    with pytest.raises(ConfigError, match="without --token"):
        ServerSettings(host="0.0.0.0")


def test_budget_and_body_timeout_flags_reach_the_settings() -> None:
    s = _parse("--max-total-tokens", "1000", "--body-timeout-s", "2.5")
    assert (s.max_total_tokens, s.body_timeout_s) == (1000, 2.5)
    with pytest.raises(ConfigError, match="max_total_tokens"):
        _parse("--max-total-tokens", "10")  # below the default generation limit
