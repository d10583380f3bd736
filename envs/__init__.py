"""The five thesis tasks as Gymnasium environments (see envs/README.md)."""
