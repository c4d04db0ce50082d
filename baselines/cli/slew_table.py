"""``sc-baselines slew-table``: the slew time/energy table of thesis Figs. 3.9-3.10 and
Table 3.4; its flags and handler are ``baselines.ocp.slew_table.table``'s."""

from __future__ import annotations

from baselines.cli.command import Command
from baselines.ocp.slew_table.table import add_slew_table_arguments, run_slew_table_command

__all__ = ["COMMANDS"]

COMMANDS = (
    Command("slew-table", "slew time/energy table over axes x angles (thesis Figs. 3.9-3.10, "
            "Table 3.4)", add_slew_table_arguments, run_slew_table_command,
            description="Solve the Minimum-Time Slew OCP over N equidistributed axes times M "
            "magnitudes in a process pool; rows are appended as they finish, --resume skips "
            "finished rows, --fit writes the T = a theta^b and E = c theta + d models."),
)
