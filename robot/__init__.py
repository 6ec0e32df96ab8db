"""The robot world and the application: a pymunk Pioneer 3-DX with a laser ranger, the
paper's tasks as Gymnasium environments, demonstrators, MCAP logs, the experiments and the
``fuzzy-skills`` command line."""
