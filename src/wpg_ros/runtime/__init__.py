"""What every node and the launcher stand on: the node base class, diagnostics, parameters,
the executor, child processes, the suite launcher and the DDS environment."""
