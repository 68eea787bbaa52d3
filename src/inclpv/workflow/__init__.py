"""The pipeline around the method: configuration files, versioned artifacts, the stages the
Snakemake rules call, figures, reports, notebooks, the command line and its job server.
Nothing below this layer imports it (the layers contract in ``pyproject.toml``)."""
