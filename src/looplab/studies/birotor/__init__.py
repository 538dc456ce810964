"""The CTC paper's simulation studies (Varga et al. 2021), one module per figure."""
