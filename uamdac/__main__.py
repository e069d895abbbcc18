"""``python -m uamdac``: the thin Hydra entry point; the work is in :func:`uamdac.app.execute`."""

import os
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from uamdac.config import register_configs

register_configs()


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    from uamdac.app import execute

    code = execute(cfg, Path(HydraConfig.get().runtime.output_dir))
    if code:
        sys.exit(code)


def cli() -> None:
    """Run :func:`main`, turning Hydra's multi-line composition errors (a typo, a wrong type,
    an unknown option) into one line naming the key. ``HYDRA_FULL_ERROR=1`` keeps Hydra's own
    report with its stack trace."""
    if os.environ.get("HYDRA_FULL_ERROR") == "1":
        main()
        return
    os.environ["HYDRA_FULL_ERROR"] = "1"  # let the exception reach us instead of Hydra's printer
    try:
        main()
    except (HydraException, OmegaConfBaseException) as exc:
        from uamdac.app import EXIT_BAD_INPUT, one_line

        print(f"uamdac: error: {one_line(exc)}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


if __name__ == "__main__":
    cli()
