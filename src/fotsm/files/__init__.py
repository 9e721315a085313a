"""Files: controllers with their learned state (`controller_file`), experiment files (TOML) with
their schema (`experiment_schema`) and loading (`experiment_file`)."""
