"""matplotlib on the headless Agg backend, imported only when a figure is drawn."""


def pyplot():
    """Return ``matplotlib.pyplot`` with the Agg backend selected."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
