"""Studies of the lubrication model: work-precision (bench), stiff and extreme cases
(stability), and the py-pde form of the same equations used as a comparison solver."""
