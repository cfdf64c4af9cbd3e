"""PNGs of the sheet: 3D surface coloured by Gaussian curvature (like Fig 1e,f), height series."""
import numpy as np


def node_curvature(gaussian_curvature, nodes):
    """K on the (n_i, n_j) node grid with each edge node showing its inner neighbour: the angle deficit
    on the edge also holds the edge's geodesic curvature (the paper's maps are smooth up to the edge)."""
    n_i, n_j = nodes
    K = np.asarray(gaussian_curvature, float).reshape(n_i, n_j).copy()
    K[0, :], K[-1, :] = K[1, :], K[-2, :]
    K[:, 0], K[:, -1] = K[:, 1], K[:, -2]
    return K


def face_curvature(gaussian_curvature, nodes, scale=None):
    """Per-face K / scale (mean of the four nodes) and the scale used: `scale` where given (one
    scale across a figure's panels, so that a nearly flat sheet stays pale), else this sheet's own
    max|K| (1 for a flat sheet)."""
    K = node_curvature(gaussian_curvature, nodes)
    kmax = float(np.max(np.abs(K))) if scale is None else float(scale)
    kmax = kmax if kmax > 0 else 1.0
    return 0.25 * (K[:-1, :-1] + K[1:, :-1] + K[:-1, 1:] + K[1:, 1:]) / kmax, kmax


def sheet_png(snap, nodes, time_s, path, dpi=80):
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import cm, colors

    n_i, n_j = nodes
    p = snap["positions"]
    X, Y, Z = (p[:, q].reshape(n_i, n_j) for q in range(3))
    Kf, kmax = face_curvature(snap["gaussian_curvature"], nodes)
    norm = colors.Normalize(-1.0, 1.0)
    fig = plt.figure(figsize=(5.0, 4.0))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(X, Y, Z, facecolors=cm.coolwarm(norm(np.clip(Kf, -1, 1))), rstride=1, cstride=1,
                    linewidth=0.2, edgecolor="k", shade=False)
    span = max(np.ptp(X), np.ptp(Y))
    ax.set_xlim(X.mean() - span / 2, X.mean() + span / 2)
    ax.set_ylim(Y.mean() - span / 2, Y.mean() + span / 2)
    ax.set_zlim(0.0, max(span / 2, Z.max()))
    ax.set_xlabel("x / dx")
    ax.set_ylabel("y / dx")
    ax.set_zlabel("z / dx")
    ax.set_title(f"t = {time_s / 60:.1f} min;  K / max|K|  (max|K| = {kmax:.3g} dx$^{{-2}}$)", fontsize=9)
    m = cm.ScalarMappable(norm=norm, cmap=cm.coolwarm)
    fig.colorbar(m, ax=ax, shrink=0.6, pad=0.1)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def heights_png(series, path, r0, dpi=80):
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    t = series["time_s"] / 60.0
    fig, ax = plt.subplots(figsize=(5.0, 3.2))
    ax.plot(t, series["centre_height"] / r0, "k-", label="centre")
    for q, name in enumerate(("corner (0,0)", "corner (n,0)", "corner (n,n)", "corner (0,n)")):
        ax.plot(t, series["corner_heights"][:, q] / r0, lw=1, label=name)
    ax.set_xlabel("t (min)")
    ax.set_ylabel("height / r0")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
