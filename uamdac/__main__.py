"""``python -m uamdac``: the thin Hydra entry point; the work is in :func:`uamdac.app.execute`."""

import os
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from uamdac.config import register_configs
from uamdac.errors import SweepFailed

register_configs()


@hydra.main(version_base="1.3", config_path="conf", config_name="config")
def main(cfg: DictConfig) -> str | None:
    hydra_cfg = HydraConfig.get()
    outdir = Path(hydra_cfg.runtime.output_dir)
    if hydra_cfg.mode == RunMode.MULTIRUN:
        from uamdac.sweep import run_job

        return run_job(cfg, outdir, Path(hydra_cfg.sweep.dir), list(hydra_cfg.overrides.task))
    from uamdac.app import execute

    code = execute(cfg, outdir)
    if code:
        sys.exit(code)
    return None


def cli() -> None:
    """The ``uamdac`` command: ``--version`` prints uamdac's version (Hydra's own would
    otherwise answer it); everything else goes to :func:`main`, with Hydra's multi-line
    composition errors (a typo, a wrong type, an unknown option) turned into one line naming
    the key. ``HYDRA_FULL_ERROR=1`` keeps Hydra's own report with its stack trace."""
    if sys.argv[1:] == ["--version"] or sys.argv[1:] == ["-V"]:
        from uamdac import __version__

        print(f"uamdac {__version__}")
        return
    if os.environ.get("HYDRA_FULL_ERROR") == "1":
        os.environ["UAMDAC_TRACEBACK"] = "1"  # uamdac.app.TRACEBACK_ENV
        main()
        return
    os.environ["HYDRA_FULL_ERROR"] = "1"  # let the exception reach us instead of Hydra's printer
    try:
        main()
    except (HydraException, OmegaConfBaseException) as exc:
        from uamdac.app import EXIT_BAD_INPUT, one_line

        print(f"uamdac: error: {one_line(exc)}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
    except SweepFailed as exc:
        print(f"uamdac: error: {exc}", file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt:  # before or after a run's own handler (uamdac.app.execute)
        print("uamdac: interrupted (Ctrl-C)", file=sys.stderr)
        sys.exit(130)
    except OSError as exc:  # e.g. Hydra cannot create the run folder
        where = exc.filename or "a file"
        print(f"uamdac: error: cannot write {where}: {exc.strerror or exc}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    cli()
