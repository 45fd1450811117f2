"""Tables, figures and the offline explorer page written from tradespace and run results."""
