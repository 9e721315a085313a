"""The paper's laws: model based (Eqs. 6-9), model free (Eqs. 23, 28, 29), their shared adaptive
part (Eqs. 2, 5, 9, 29), and the linear full-order case of Remark 6."""
