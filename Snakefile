# reebkin: kinematic structure of a moving person from multi-view video (see README.md).
import sys
from pathlib import Path

from snakemake.common.configfile import load_configfile
from snakemake.logging import logger
from snakemake.utils import min_version

from reebkin.config import check_config, run_config
from reebkin.errors import ReebkinError

min_version("9.0")


configfile: "config/config.yaml"


# Snakemake merges each --configfile over config/config.yaml; a user's file that names datasets
# replaces the default run's instead (README "Configuration"). The run config is then checked
# (one line naming the bad key) and completed with every default before any job.
try:
    _user = [load_configfile(f) for f in workflow.overwrite_configfiles]
    _run = run_config(load_configfile("config/config.yaml") if Path("config/config.yaml").exists() else {},
                      _user, dict(workflow.config_settings.config))
    _run = check_config(_run)
except ReebkinError as exc:
    # One line naming the key, as the stages report (a WorkflowError would add its own header).
    print(f"reebkin: error: {exc}", file=sys.stderr)
    sys.exit(1)
if any("datasets" in u for u in _user):
    logger.info(f"Datasets {', '.join(_run['datasets'])} (of the --configfile) replace config/config.yaml's.")
config.clear()
config.update(_run)


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/synth.smk"
include: "workflow/rules/check.smk"
include: "workflow/rules/shape.smk"
include: "workflow/rules/kinematics.smk"
include: "workflow/rules/evaluate.smk"
include: "workflow/rules/report.smk"


# A studio's deleted input file (a mask, a video, its calibration) stops the run here, naming it:
# Snakemake itself would keep the outputs made from it (common.smk, check_studio_inputs). Only
# the main process checks; a cluster job's own Snakemake needs no second look.
if workflow.is_main_process:
    try:
        check_studio_inputs(config["datasets"])
    except (ReebkinError, WorkflowError) as exc:
        print(f"reebkin: error: {exc}", file=sys.stderr)
        sys.exit(1)


rule all:
    input:
        get_final_outputs,
