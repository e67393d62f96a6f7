# Unscrewing by one turn loosens ?target: it stays in ?other but no longer secures anything.
PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
INSERT { GRAPH ?world { ?target fa:isLoosened true } }
WHERE {
  VALUES (?world ?asm ?arm ?target ?other) { $BINDINGS }
}
