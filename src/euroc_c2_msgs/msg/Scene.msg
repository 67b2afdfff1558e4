# A scene the task selector can start: its name and its public description (YAML).
string name
string description_yaml
