"""The bundled scenarios and studies, installed as the package ``teleop_scenarios``
(``teleop-cosim scenarios`` lists them and copies them into a folder; ``teleop-cosim run
NAME`` runs one by name). Nothing here is imported: the JSON files are the content."""
