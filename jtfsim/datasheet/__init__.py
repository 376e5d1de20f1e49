"""The one-page joint datasheet (`jtfsim datasheet`): its numbers, taken from the same functions as
`jtfsim analyze` and `jtfsim design`, and the page they are drawn on (plots/datasheet.py)."""
